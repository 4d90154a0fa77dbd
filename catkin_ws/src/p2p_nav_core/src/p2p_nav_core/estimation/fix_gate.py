"""The fix gate of odometry_source: a Mahalanobis test of each GPS fix against the
prediction, with re-initialisation after persistent rejection."""
import math

# Chi-square(2) quantile of the fix gate: P(d^2 > 18.42) = 1e-4 for a consistent fix.
DEFAULT_GATE_CHI2 = 18.42
# Rejections this long re-initialise the filter (s): ten fixes at 10 Hz.
DEFAULT_MAX_REJECTED_S = 1.0
# Accepted fixes in a row before the estimate is trusted after a (re)start.
DEFAULT_CONSISTENT_FIXES = 3


class FixGate:
    """Mahalanobis gate on GPS fixes, with re-initialisation after persistent rejection.

    :meth:`judge` gets each new fix's NIS (see PoseKalman.position_nis) and the time (s):

    * ``'accept'``: d^2 <= chi2, use the fix;
    * ``'reject'``: an outlier (a jump far outside the fix's covariance); drop it, the
      filter keeps predicting;
    * ``'reinit'``: fixes have been rejected for ``max_rejected_s`` (the filter, not the
      GPS, may be wrong): the caller resets the filter, which restarts from the next fix.

    After a (re)start, :attr:`trusted` is False until ``consistent_fixes`` fixes in a row
    were accepted: the robot stays stopped until the GPS agrees with itself. Once trusted,
    a rejected fix is only a missing one (the caller's fix timeout, counted from the last
    accepted fix, stops the robot when they go on). ``chi2`` 0 disables the gate (every
    fix accepted)."""

    def __init__(self, chi2=DEFAULT_GATE_CHI2, max_rejected_s=DEFAULT_MAX_REJECTED_S,
                 consistent_fixes=DEFAULT_CONSISTENT_FIXES):
        if not (math.isfinite(chi2) and chi2 >= 0.0):
            raise ValueError(f'gate_chi2: must be >= 0 (0 = no gate), got {chi2}')
        if not (math.isfinite(max_rejected_s) and max_rejected_s > 0.0):
            raise ValueError(f'max_rejected_s: must be > 0, got {max_rejected_s}')
        if int(consistent_fixes) != consistent_fixes or consistent_fixes < 1:
            raise ValueError(f'consistent_fixes: must be an integer >= 1, got '
                             f'{consistent_fixes}')
        self.chi2 = float(chi2)
        self.max_rejected_s = float(max_rejected_s)
        self.consistent_fixes = int(consistent_fixes)
        self.rejected_total = 0
        self.accepted_total = 0
        self.max_accepted_nis = 0.0     # the largest d^2 let through (is chi2 too tight?)
        self.restart()

    def restart(self):
        """A new filter: no fix accepted yet, nothing being rejected."""
        self._first_rejected_s = None
        self._accepted_in_row = 0

    def initialized_from_fix(self):
        """The filter was initialised from a fix: it counts as the first accepted one."""
        self._first_rejected_s = None
        self._accepted_in_row = 1

    @property
    def trusted(self):
        """Whether ``consistent_fixes`` fixes in a row were accepted since the (re)start."""
        return self._accepted_in_row >= self.consistent_fixes

    @property
    def rejecting_since_s(self):
        """Time (s) of the first fix of the current run of rejections, or None."""
        return self._first_rejected_s

    def judge(self, nis, now_s):
        """The verdict on one new fix: ``'accept'``, ``'reject'`` or ``'reinit'``.

        ``nis``: the fix's normalised innovation squared (a non-finite one is rejected,
        unless ``chi2`` is 0); ``now_s``: its time (s), on the clock of ``max_rejected_s``.
        See the class doc.
        """
        if self.chi2 == 0.0 or (math.isfinite(nis) and nis <= self.chi2):
            self._first_rejected_s = None
            self._accepted_in_row += 1
            self.accepted_total += 1
            if math.isfinite(nis):
                self.max_accepted_nis = max(self.max_accepted_nis, nis)
            return 'accept'
        self.rejected_total += 1
        if not self.trusted:
            self._accepted_in_row = 0       # not consistent yet: start counting again
        if self._first_rejected_s is None:
            self._first_rejected_s = now_s
        if now_s - self._first_rejected_s >= self.max_rejected_s:
            self.restart()
            return 'reinit'
        return 'reject'
