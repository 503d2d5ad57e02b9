"""vrdemo: assembly demonstrations recorded in VR, turned into robot tasks."""
__version__ = "0.1.0"
