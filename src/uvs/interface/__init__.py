"""Observers of a servo run: a step recorder and its plots. They watch; they never steer."""

from uvs.interface.recorder import RunRecorder, read_steps

__all__ = ["RunRecorder", "read_steps"]
