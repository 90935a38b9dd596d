"""A hand-built stand-in for a problem with rigid bodies (natural coordinates)."""

import numpy as np
import scipy.sparse as sp


class Bodies:
    """A hand-built problem of rigid bodies in natural coordinates ``(x, y, c, s)``
    after ``extra`` leading coordinates (standing in for beam DOFs; the rotation of an
    attachment ``"node"`` is the pair ``q[2 node : 2 node + 2]``, like a beam director
    that need not be unit)."""

    def __init__(self, bodies, extra=0):
        self.bodies = bodies  # (position, angle)
        self.extra = extra
        self.ndof = extra + 4 * len(bodies)
        q0 = np.zeros(self.ndof)
        q0[:extra] = np.tile([0.0, 1.0], extra // 2)
        for i, (p, a) in enumerate(bodies):
            q0[extra + 4 * i : extra + 4 * i + 4] = [p[0], p[1], np.cos(a), np.sin(a)]
        self.q0 = q0

    def attachment_point(self, att):
        D = np.zeros((2, self.ndof))
        if att.kind == "ground":
            return sp.csr_matrix(D), np.asarray(att.point, float)
        if att.kind == "node":
            D[:, 2 * att.node : 2 * att.node + 2] = np.eye(2)
            return sp.csr_matrix(D), np.zeros(2)
        (x, y), a = self.bodies[att.body]
        px, py = np.array([[np.cos(a), np.sin(a)], [-np.sin(a), np.cos(a)]]) @ (
            np.asarray(att.point) - (x, y)
        )
        k = self.extra + 4 * att.body
        D[:, k : k + 4] = [[1.0, 0.0, px, -py], [0.0, 1.0, py, px]]
        return sp.csr_matrix(D), np.zeros(2)

    def attachment_rotation(self, att):
        E = np.zeros((2, self.ndof))
        if att.kind == "ground":
            return sp.csr_matrix(E), np.array([1.0, 0.0])
        if att.kind == "node":
            E[:, 2 * att.node : 2 * att.node + 2] = np.eye(2)
            return sp.csr_matrix(E), np.zeros(2)
        k = self.extra + 4 * att.body
        E[:, k + 2 : k + 4] = np.eye(2)
        return sp.csr_matrix(E), np.zeros(2)
