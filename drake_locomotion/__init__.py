"""drake_locomotion: unified long-term and reactive trajectory optimization for legged
locomotion on a point-mass model, built on Drake."""

__version__ = "0.1.0"
