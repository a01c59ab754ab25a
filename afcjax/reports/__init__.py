"""Figures and their stamps: the plotting functions every command draws through, the stamp that
ties a committed PNG to its drawing code and data, and the trade-off front's report."""
