"""crmsim: compound rotation modulation simulator for rotary semi-strapdown INS."""
__version__ = "0.3.1"
