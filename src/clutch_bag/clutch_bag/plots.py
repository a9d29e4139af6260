"""PNG figures in the style of Gkinis et al. (2019) Figs. 5–8 (matplotlib, Agg backend).

``<stem>_disc.png``: clutch-disc angular displacement [rad], angular velocity [rad/s]
(flywheel dashed) and angular acceleration [rad/s²] against time; lock-ups marked.
``<stem>_temperatures.png``: bulk temperatures of disc (lining), flywheel and pressure
plate [°C]. Several series (``compare``) are overlaid, one colour per bag. No rclpy here.
"""
from pathlib import Path

import matplotlib

matplotlib.use('Agg')
import matplotlib.pyplot as plt  # noqa: E402  (after the backend is chosen)

from clutch_dynamics.engagement_metrics import lockup_times  # noqa: E402


def plot_disc(series_list, labels, path):
    fig, axes = plt.subplots(3, 1, sharex=True, figsize=(8, 9))
    for index, (series, label) in enumerate(zip(series_list, labels)):
        colour = f'C{index}'
        drive = series['driveline_state']
        axes[0].plot(drive['t'], drive['disc_angle'], colour, label=label)
        axes[1].plot(drive['t'], drive['disc_speed'], colour, label=f'{label} disc')
        axes[1].plot(drive['t'], drive['flywheel_speed'], colour, linestyle='--',
                     linewidth=0.8, label=f'{label} flywheel')
        axes[2].plot(drive['t'], drive['disc_acceleration'], colour, linewidth=0.8,
                     label=label)
        contact = series['clutch_contact']
        for t_lock in lockup_times(contact['t'], contact['state']) if len(contact['t']) else ():
            for axis in axes:
                axis.axvline(t_lock, color=colour, linestyle=':', linewidth=0.8)
    axes[0].set_ylabel('disc angular\ndisplacement [rad]')
    axes[1].set_ylabel('angular velocity [rad/s]')
    axes[2].set_ylabel('disc angular\nacceleration [rad/s²]')
    axes[2].set_xlabel('time [s]')
    for axis in axes:
        axis.grid(True, linewidth=0.3)
        axis.legend(fontsize='small')
    fig.suptitle('Clutch disc (dotted: lock-up)')
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def plot_temperatures(series_list, labels, path):
    fig, axis = plt.subplots(figsize=(8, 4.5))
    for index, (series, label) in enumerate(zip(series_list, labels)):
        temps = series['clutch_temperatures']
        for body, style in (('disc', '-'), ('pressure_plate', '--'), ('flywheel', ':')):
            axis.plot(temps['t'], temps[body], f'C{index}', linestyle=style,
                      label=f'{label} {body.replace("_", " ")}')
    axis.set_xlabel('time [s]')
    axis.set_ylabel('bulk temperature [°C]')
    axis.grid(True, linewidth=0.3)
    axis.legend(fontsize='small')
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def plot_all(series_list, labels, out_dir, stem):
    """Write both figures into ``out_dir``; return their paths."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = [out_dir / f'{stem}_disc.png', out_dir / f'{stem}_temperatures.png']
    plot_disc(series_list, labels, paths[0])
    plot_temperatures(series_list, labels, paths[1])
    return paths
