"""Matplotlib without a display, loaded only when a figure is made."""


def pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt
