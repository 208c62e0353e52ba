"""Figs. 7-9: quasiperiodic responses of symmetric sets 3 and 6."""

from _common import run_figures

if __name__ == "__main__":
    run_figures(__file__, __doc__, ["fig7", "fig8", "fig9a", "fig9b"])
