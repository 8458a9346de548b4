"""uvs: uncalibrated visual servoing of robot arms with RGB-D cameras."""

__version__ = "0.1.0"
