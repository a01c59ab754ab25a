"""Figures and their stamps: the plotting functions every command draws through, the stamp that
ties a committed PNG to its drawing code and data, and the reports of the linear analysis, the
envelope and a trade-off front."""
