"""Where in the profile the player is: a pure state machine over stamps [ns].

Profile time of a stamp s [ns] while playing is ``(s - origin_ns) / 1e9`` [s], where the
origin is the first stamp played after ``start()``; while paused the profile time stays at
the pause stamp's; ``resume()`` shifts the origin by the paused span, so playback continues
where it paused. The offline simulation reproduces the player's values exactly with
``profile.clamp_load_at((stamps_ns - origin_ns) / 1e9)``.
"""
import enum


class PlayerState(enum.Enum):
    STOPPED = 'stopped'     # nothing published
    PLAYING = 'playing'     # profile time advances with the stamps
    PAUSED = 'paused'       # publishing continues, profile time frozen


class Playhead:
    def __init__(self):
        self.state = PlayerState.STOPPED
        self._origin_ns = None
        self._paused_at_ns = None

    def start(self):
        """Play from profile time 0 at the next stamp. Returns (accepted, message)."""
        if self.state is not PlayerState.STOPPED:
            return False, f'already {self.state.value}; stop first to restart'
        self.restart()
        return True, 'playing from profile time 0 s at the next period'

    def restart(self):
        """Play from profile time 0 at the next stamp, whatever the state (a new profile)."""
        self.state, self._origin_ns, self._paused_at_ns = PlayerState.PLAYING, None, None

    def pause(self, stamp_ns):
        """Freeze profile time at that of ``stamp_ns`` (the next stamp to be published)."""
        if self.state is not PlayerState.PLAYING:
            return False, f'cannot pause when {self.state.value}'
        self.profile_time_s(stamp_ns)          # fixes the origin if nothing was played yet
        self.state, self._paused_at_ns = PlayerState.PAUSED, stamp_ns
        return True, f'paused at profile time {self.profile_time_s(stamp_ns):.6f} s'

    def resume(self, stamp_ns):
        """Continue from the paused profile time at ``stamp_ns``."""
        if self.state is not PlayerState.PAUSED:
            return False, f'cannot resume when {self.state.value}'
        self._origin_ns += stamp_ns - self._paused_at_ns
        self.state, self._paused_at_ns = PlayerState.PLAYING, None
        return True, f'resumed at profile time {self.profile_time_s(stamp_ns):.6f} s'

    def stop(self):
        if self.state is PlayerState.STOPPED:
            return False, 'already stopped'
        self.state, self._origin_ns, self._paused_at_ns = PlayerState.STOPPED, None, None
        return True, 'stopped'

    def profile_time_s(self, stamp_ns):
        """Profile time [s] of a stamp [ns]; the first call after start fixes the origin."""
        if self.state is PlayerState.STOPPED:
            raise RuntimeError('no profile time while stopped')
        if self._origin_ns is None:
            self._origin_ns = stamp_ns
        played_ns = self._paused_at_ns if self.state is PlayerState.PAUSED else stamp_ns
        return (played_ns - self._origin_ns) / 1e9
