# sim: see issues
