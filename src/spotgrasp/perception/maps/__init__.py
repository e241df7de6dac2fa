"""Maps of the other things the cameras see: the named objects (obstacles.py) and the unnamed
ones, read off depth (unknown.py), for the planning scene and Spot's avoidance."""
