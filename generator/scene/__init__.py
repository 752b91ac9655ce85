"""What a render job renders, as pure data: the scene spec (`spec.py`) and the egocentric camera
rig on a virtual body (`cameras.py`)."""
