"""Matplotlib without a display (the Agg backend), for every figure of the reports."""
import matplotlib

matplotlib.use('Agg')

from matplotlib.animation import FuncAnimation, PillowWriter  # noqa: E402, F401, I100
import matplotlib.pyplot as plt  # noqa: E402, F401, I100, I202
