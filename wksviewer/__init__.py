"""wksviewer: see and touch the Wave Kernel Signature (Aubry, Schlickewei & Cremers 2011)."""

__version__ = "0.1.0"
