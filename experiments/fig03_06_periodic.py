"""Figs. 3-6: period-1, -2, -3 and -12 responses of symmetric set 1 at n = 1.54 omega_n."""

from _common import run_figures

if __name__ == "__main__":
    run_figures(__file__, __doc__, ["fig3", "fig4", "fig5", "fig6"])
