"""The band model of each transmission level as numba kernels, one module each, below the levels'
classes (``transmission.ideal`` … ``transmission.elastic``) and the dispatch by level id
(``transmission.kernel``)."""
