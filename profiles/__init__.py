"""yoshifab's profiles, installed as package data (``yoshifab.profiles``):
design (``table2.toml``) and printer (``ultimaker-s5.toml``) TOML, and the
slicer settings ``yoshifab slice`` uses (PrusaSlicer .ini, Cura .json)."""
