"""uavfire: a benchmarking harness for multi-UAV urban fire-rescue path planning."""

__version__ = "0.1.0"
