"""Draw docs/engagement.png, the README figure: the paper's engagement (Fig. 2
reconstruction) with the new and the worn lining on the coupled model.

    source scripts/env.sh && python docs/make_figure.py
"""
from pathlib import Path

import matplotlib
matplotlib.use('Agg')
import matplotlib.pyplot as plt  # noqa: E402

from clutch_bringup.paper_scenarios import single_engagement  # noqa: E402

HERE = Path(__file__).resolve().parent


def main():
    fig, axes = plt.subplots(3, 1, figsize=(7, 7.5), sharex=True)
    for lining, colour in (('new', 'tab:red'), ('worn', 'tab:blue')):
        r = single_engagement(lining)
        samples = r.samples()
        t = r.t
        disc = [s.disc_speed for s in samples]
        flywheel = [s.flywheel_speed for s in samples]
        axes[0].plot(t, flywheel, color=colour, lw=0.8, ls='--')
        axes[0].plot(t, disc, color=colour, lw=1.0, label=f'{lining} lining: disc (flywheel dashed)')
        axes[1].plot(t, [s.alpha[2] for s in samples], color=colour, lw=0.6, label=lining)
        axes[2].plot(t, r.column('disc_temperature'), color=colour, label=f'{lining}: lining')
        axes[2].plot(t, r.column('pressure_plate_temperature'), color=colour, ls=':',
                     label=f'{lining}: pressure plate')
    axes[0].set_ylabel('angular velocity [rad/s]')
    axes[1].set_ylabel('disc acceleration [rad/s²]')
    axes[2].set_ylabel('temperature [°C]')
    axes[2].set_xlabel('time [s]')
    axes[0].legend(fontsize=8)
    axes[1].legend(fontsize=8)
    axes[2].legend(fontsize=8, ncol=2)
    axes[0].set_title('Take-off, Fig. 2 clamp load: the new lining judders before lock-up')
    fig.tight_layout()
    fig.savefig(HERE / 'engagement.png', dpi=90)


if __name__ == '__main__':
    main()
