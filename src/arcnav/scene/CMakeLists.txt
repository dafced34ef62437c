# scene: see issues
