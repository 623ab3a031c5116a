"""The digital twin: plant and servo kernels, the cycle engine, the simulated controller, recordings."""

from .controller import ControllerError, SimController
from .recording import Recording, read_recording

__all__ = ["SimController", "ControllerError", "Recording", "read_recording"]
