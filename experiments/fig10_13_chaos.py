"""Figs. 10-13: chaotic responses, with their largest Lyapunov exponents."""

from _common import run_figures

if __name__ == "__main__":
    run_figures(__file__, __doc__, ["fig10", "fig11", "fig12", "fig13"])
