"""An example binsim method plug-in (``centred-nn``); see ``method.py`` and this folder's README."""
