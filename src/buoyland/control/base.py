"""The contract every controller honours, and the reference row every controller reads.

The contract every controller honours: forces and moments from estimates and references,
for a batch, with the batch size checked before any compiled kernel reads parameter rows.
"""

from __future__ import annotations

import numpy as np

from .allocation import _check_batch

__all__ = ["BatchController", "NR", "R_ATT", "R_ATT_ON", "R_POS", "R_PSI", "R_VFF", "R_ZMODE"]

#: the reference row every controller reads, one per vehicle: the position set-point (NED, m),
#: the velocity feed-forward (NED, m/s), the height mode (1: the height loop holds the
#: set-point's z; 0: velocity mode, K_z = 0, Eq. 7-104, the descent follows the feed-forward)
#: and the yaw (rad); then an attitude band, roll and pitch in the heading frame (rad), and
#: its half-width ``R_ATT_ON`` (rad): where it is over 0 the velocity loop's roll and pitch
#: commands are held within it of the band's centre (the mission's deck matching at
#: touchdown, docs/design.md, "Landing on a rolling deck"; a tiny half-width replaces the
#: commands); 0 (a row of zeros) leaves the attitude to the velocity loop
R_POS, R_VFF, R_ZMODE, R_PSI, R_ATT, R_ATT_ON = 0, 3, 6, 7, 8, 10
NR = 11


class BatchController:
    """Base of the controllers: ``command`` checks the batch and calls ``_command``.

    Subclasses set ``name``, ``needs_imu`` and ``params`` (one row per vehicle) and implement
    ``_command(xh, ref, dt, out, imu, u_prev, active)``.
    """

    name = ""
    needs_imu = False
    params: np.ndarray

    def command(
        self,
        xh: np.ndarray,
        ref: np.ndarray,
        dt: float,
        out: np.ndarray,
        imu: np.ndarray | None = None,
        u_prev: np.ndarray | None = None,
        active: np.ndarray | None = None,
    ) -> np.ndarray:
        """Forces and moments ``[M_x, M_y, M_z, F_z]`` for state estimates ``xh``.

        Parameters
        ----------
        xh : (N, >=12) array
            State estimates in the plant layout.
        ref : (N, NR) array
            Reference rows.
        dt : float
            Control step (s).
        out : (N, 4) array
            Output.
        imu : (N, 6) array, optional
            Measured specific force and body rates (the incremental law needs them).
        u_prev : (N, 4) array, optional
            Motor inputs commanded over the last step (the incremental law needs them).
        active : (N,) bool array, optional
            The vehicles still flying (default: all); the others' rows of ``out`` and their
            controller states are left as they are (an ended vehicle costs nothing).
        """
        _check_batch(xh, self.params)
        if active is None:
            active = np.ones(xh.shape[0], dtype=bool)
        self._command(xh, ref, dt, out, imu, u_prev, active)
        return out

    def _command(
        self,
        xh: np.ndarray,
        ref: np.ndarray,
        dt: float,
        out: np.ndarray,
        imu: np.ndarray | None,
        u_prev: np.ndarray | None,
        active: np.ndarray,
    ) -> None:
        raise NotImplementedError
