"""The Foxglove layout the project ships, and a preview of it drawn from a bag.

`PANELS` is the one definition: five Plot panels of Foxglove message paths (engine,
flywheel and disc speed; slip speed; friction torque; clamp load in use and commanded; the
three temperatures), plotted against the messages' header stamps, so a lockstep bag shows
simulated time and a realtime run the system clock. `layout_json()` is the Foxglove layout
file (share/clutch_bag/config/clutch_hil.foxglove-layout.json, written by
``docs/make_foxglove_layout.py``); it opens a recorded bag or the live foxglove_bridge
with no editing. `preview()` draws the same panels from a bag with matplotlib, for where
no Foxglove app runs. No rclpy here.
"""
import json
import re
from collections import defaultdict

#: (panel title, ((Foxglove message path, legend label), ...)); the engine is inertia 0 of
#: the driveline (DrivelineState.inertia_names: engine, flywheel, clutch_disc, ...)
PANELS = (
    ('Speeds [rad/s]', (('/driveline_state.angular_velocity[0]', 'engine'),
                        ('/clutch_contact.flywheel_speed', 'flywheel'),
                        ('/clutch_contact.disc_speed', 'clutch disc'))),
    ('Slip speed [rad/s]', (('/clutch_contact.slip_speed', 'flywheel - disc'),)),
    ('Friction torque [N m]', (('/clutch_contact.friction_torque', 'clutch friction torque'),)),
    ('Clamp load [N]', (('/clutch_contact.clamp_load', 'in use'),
                        ('/clamp_load.clamp_load', 'commanded'))),
    ('Temperatures [degC]', (('/clutch_temperatures.disc_temperature', 'disc (lining)'),
                             ('/clutch_temperatures.flywheel_temperature', 'flywheel'),
                             ('/clutch_temperatures.pressure_plate_temperature',
                              'pressure plate'))),
)
_PATH = re.compile(r'^(/[\w/]+)\.(\w+)(?:\[(\d+)\])?$')


def parse_path(path):
    """(topic, field, index or None) of a message path of PANELS."""
    match = _PATH.match(path)
    if not match:
        raise ValueError(f'not a message path of the form /topic.field[index]: {path!r}')
    topic, field, index = match.groups()
    return topic, field, None if index is None else int(index)


def _panel_id(index):
    return f'Plot!clutch{index}'


def layout_json():
    """The Foxglove layout (a JSON text) of PANELS: two columns of plots."""
    config = {}
    for index, (title, series) in enumerate(PANELS):
        config[_panel_id(index)] = {
            'foxglovePanelTitle': title,
            'paths': [{'value': path, 'enabled': True, 'timestampMethod': 'headerStamp',
                       'label': label} for path, label in series],
            'showXAxisLabels': True, 'showYAxisLabels': True, 'showLegend': True,
            'legendDisplay': 'floating', 'isSynced': True, 'xAxisVal': 'timestamp',
        }

    def column(ids):
        if len(ids) == 1:
            return ids[0]
        return {'direction': 'column', 'first': ids[0], 'second': column(ids[1:]),
                'splitPercentage': 100 / len(ids)}

    ids = [_panel_id(i) for i in range(len(PANELS))]
    layout = {'direction': 'row', 'first': column(ids[:3]), 'second': column(ids[3:]),
              'splitPercentage': 50}
    document = {'configById': config, 'globalVariables': {}, 'userNodes': {},
                'playbackConfig': {'speed': 1}, 'layout': layout}
    return json.dumps(document, indent=2) + '\n'


def series_of(bag_dir):
    """{path: ([header stamp s], [value])} of every path of PANELS in the bag (rosbags
    decoding, like Foxglove's paths: field, then index)."""
    from clutch_bag.bag_reader import BagReader, MessageDecoder
    from clutch_common.stamps import join_ns, seconds
    wanted = defaultdict(list)           # topic -> [(path, field, index)]
    for _, series in PANELS:
        for path, _ in series:
            topic, field, index = parse_path(path)
            wanted[topic].append((path, field, index))
    decoder = MessageDecoder()
    out = {path: ([], []) for paths in wanted.values() for path, _, _ in paths}
    for raw in BagReader(bag_dir, progress=False).messages(set(wanted)):
        message = decoder.decode(raw)
        stamp = message.header.stamp
        t = seconds(join_ns(stamp.sec, stamp.nanosec))
        for path, field, index in wanted[raw.channel.topic]:
            value = getattr(message, field)
            out[path][0].append(t)
            out[path][1].append(float(value if index is None else value[index]))
    return out


def preview(bag_dir, path):
    """Draw the layout's panels from the bag into a PNG at path (time from the first
    driveline_state stamp)."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    series = series_of(bag_dir)
    starts = series['/driveline_state.angular_velocity[0]'][0]
    t0 = starts[0] if starts else 0.0
    fig, axes = plt.subplots(3, 2, figsize=(11, 7.5), sharex=True)
    cells = [axes[0][0], axes[1][0], axes[2][0], axes[0][1], axes[1][1]]
    for axis, (title, paths) in zip(cells, PANELS):
        for message_path, label in paths:
            times, values = series[message_path]
            axis.plot([t - t0 for t in times], values, linewidth=0.8, label=label)
        axis.set_title(title, fontsize=10)
        axis.grid(True, linewidth=0.3)
        axis.legend(fontsize='small')
    axes[2][1].axis('off')
    for axis in (axes[2][0], axes[1][1]):
        axis.set_xlabel('time [s] (header stamps)')
        axis.xaxis.set_tick_params(labelbottom=True)
    fig.suptitle(f'clutch-hil Foxglove layout, drawn from {bag_dir.name}')
    fig.tight_layout()
    fig.savefig(path, dpi=80)
    plt.close(fig)
