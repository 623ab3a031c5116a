"""Modal analysis: spectra, FRFs and mode identification (``estimation``), and the files a test lab
exports — universal files (UFF datasets 58 and 55, ``uff``) and DAQ CSV time series (``daq_csv``),
analysed together by ``measured``."""

from .estimation import (MIN_PERIODS, FrequencyResponse, ModalEstimate, RecordingModal, analyse_recording, fit_decay,
                         frf_h1, lscf, peak_pick, psd, quadrature_shapes, require_channels, require_duration)

__all__ = ["fit_decay", "FrequencyResponse", "ModalEstimate", "RecordingModal", "psd", "frf_h1", "peak_pick", "lscf",
           "require_channels", "require_duration", "analyse_recording", "quadrature_shapes", "MIN_PERIODS"]
