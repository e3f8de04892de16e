"""uavform: the Wang & Xin (2013) optimal formation law flown at three fidelity levels."""

__version__ = "0.1.0"
