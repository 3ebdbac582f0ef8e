"""Tree kinematics: poses, velocities, partial velocities (Omega, V) and remainder accelerations.

For link k with parent p (joint frame P on p, frame C on k; all vectors inertial unless noted):

    G = R_p R_pf,  R_k = G R_j R_cf^T,  rho = R_p s_p + G d,  b = R_k s_c,  r_k = r_p + rho - b
    w_k = w_p + G H_w u_j                  Omega_k = Omega_p + G H_w
    v_k = v_p + w_p x rho + G H_v u_j - w_k x b
    V_k = V_p - [rho x] Omega_p + G H_v + [b x] Omega_k
    alpha_r,k = alpha_r,p + w_p x (G H_w u_j) + G c_w
    a_r,k = a_r,p + alpha_r,p x rho + w_p x (w_p x rho) + 2 w_p x (G H_v u_j) + G c_v
            - alpha_r,k x b - w_k x (w_k x b)

where (R_j, d, H_w, H_v, c_w = Hdot_w u_j, c_v = Hdot_v u_j) are the joint's relative kinematics in
P-frame components (see docs/architecture.md for the speeds of each joint type). Links are stored in
topological order, so one forward sweep suffices (42's "path tables" idea, as recursion).
"""

from __future__ import annotations

import math

from kanemb.description.joint_types import BY_NAME
from kanemb.kernels.jit import kernel
from kanemb.kernels.rotation import load33, mul33

# Joint-type codes from the one joint-type table (numba freezes module globals as constants).
FREE = BY_NAME["free"].code
BALL = BY_NAME["ball"].code
UNIVERSAL = BY_NAME["universal"].code
REVOLUTE = BY_NAME["revolute"].code
PRISMATIC = BY_NAME["prismatic"].code
FIXED = BY_NAME["fixed"].code


@kernel
def _quat_matrix(q, a):
    """Rotation matrix (row-major 9-tuple) of quaternion q[a:a+4] (same arithmetic as quat_to_matrix)."""
    w, x, y, z = q[a], q[a + 1], q[a + 2], q[a + 3]
    n = w * w + x * x + y * y + z * z
    s = 2.0 / n
    return (
        1.0 - s * (y * y + z * z),
        s * (x * y - w * z),
        s * (x * z + w * y),
        s * (x * y + w * z),
        1.0 - s * (x * x + z * z),
        s * (y * z - w * x),
        s * (x * z - w * y),
        s * (y * z + w * x),
        1.0 - s * (x * x + y * y),
    )


@kernel
def _axis_matrix(ax, angle):
    """Rodrigues matrix (row-major 9-tuple) about unit axis ax (same arithmetic as axis_angle_matrix)."""
    c = math.cos(angle)
    s = math.sin(angle)
    t = 1.0 - c
    x, y, z = ax[0], ax[1], ax[2]
    return (
        c + x * x * t,
        x * y * t - z * s,
        x * z * t + y * s,
        y * x * t + z * s,
        c + y * y * t,
        y * z * t - x * s,
        z * x * t - y * s,
        z * y * t + x * s,
        c + z * z * t,
    )


@kernel(inline="always")
def forward_kinematics(M, D, x, full=True):
    """Fill D.R, D.r, D.v, D.w, D.Om, D.Vp, D.ar, D.alr for state x = [q; u] (CM-origin links).

    The joint's relative kinematics (per type, as in docs/architecture.md) and the recursion in the
    module docstring, written with scalar locals. With `full`, Omega_k and V_k are formed on all of
    link k's support columns (the others stay zero, as make_data allocates them): O(links x depth).
    Without it, only the joint's own columns of link k (the columns S_k both solvers read: the
    composite-inertia assembly and the articulated-body recursion of kanemb.kernels.dynamics and
    kanemb.kernels.recursive) are written, O(links); the ancestors' columns keep what they held.
    """
    nq = M.nq
    # array fields bound once, outside the loops
    link_Rcf = M.link_Rcf
    link_Rpf = M.link_Rpf
    link_frames_eye = M.link_frames_eye
    link_ax1 = M.link_ax1
    link_ax2 = M.link_ax2
    link_nu = M.link_nu
    link_parent = M.link_parent
    link_qadr = M.link_qadr
    link_sc = M.link_sc
    link_sp = M.link_sp
    link_type = M.link_type
    link_uadr = M.link_uadr
    sup_idx = M.sup_idx
    sup_ptr = M.sup_ptr
    D_alr = D.alr
    D_ar = D.ar
    D_r = D.r
    D_v = D.v
    D_w = D.w
    q = x[:nq]
    u = x[nq:]
    GHw = D.tH[0]  # G H_w (inertial joint axes), first nuj columns
    GHv = D.tH[1]  # G H_v
    R = D.R
    Om = D.Om
    Vp = D.Vp
    nl = link_parent.shape[0]
    for k in range(nl):
        p = link_parent[k]
        jt = link_type[k]
        qa = link_qadr[k]
        ua = link_uadr[k]
        nuj = link_nu[k]
        # G = R_p Rpf ; rho = R_p sp (+ G d below)
        f00, f01, f02, f10, f11, f12, f20, f21, f22 = load33(link_Rpf, k)
        sp0, sp1, sp2 = link_sp[k, 0], link_sp[k, 1], link_sp[k, 2]
        if p >= 0:
            p00, p01, p02, p10, p11, p12, p20, p21, p22 = load33(R, p)
            if link_frames_eye[k, 0]:  # R_p times the identity
                g00, g01, g02, g10, g11, g12, g20, g21, g22 = p00, p01, p02, p10, p11, p12, p20, p21, p22
            else:
                g00, g01, g02, g10, g11, g12, g20, g21, g22 = mul33(
                    p00, p01, p02, p10, p11, p12, p20, p21, p22, f00, f01, f02, f10, f11, f12, f20, f21, f22
                )
            rho0 = p00 * sp0 + p01 * sp1 + p02 * sp2
            rho1 = p10 * sp0 + p11 * sp1 + p12 * sp2
            rho2 = p20 * sp0 + p21 * sp1 + p22 * sp2
        else:
            g00, g01, g02, g10, g11, g12, g20, g21, g22 = f00, f01, f02, f10, f11, f12, f20, f21, f22
            rho0, rho1, rho2 = sp0, sp1, sp2
        # joint relative kinematics (P axes): Rj, d, cw, cv; G H columns straight into GHw/GHv
        d0 = d1 = d2 = 0.0
        cw0 = cw1 = cw2 = 0.0
        cv0 = cv1 = cv2 = 0.0
        if jt == FREE or jt == BALL:
            qo = qa + 3 if jt == FREE else qa
            j00, j01, j02, j10, j11, j12, j20, j21, j22 = _quat_matrix(q, qo)
            if jt == FREE:
                d0, d1, d2 = q[qa], q[qa + 1], q[qa + 2]
                wc = 3
                # H_v = identity: G[:, j] (times 1, plus zeros)
                GHv[0, 0], GHv[0, 1], GHv[0, 2] = g00, g01, g02  # G H_v = G (translation in P axes)
                GHv[1, 0], GHv[1, 1], GHv[1, 2] = g10, g11, g12
                GHv[2, 0], GHv[2, 1], GHv[2, 2] = g20, g21, g22
                for i in range(3):
                    for j in range(3):
                        GHw[i, j] = 0.0
                        GHv[i, 3 + j] = 0.0
            else:
                wc = 0
                for i in range(3):
                    for j in range(3):
                        GHv[i, j] = 0.0
            # H_w = Rj  ->  G Rj (also the first factor of R_k)
            a00, a01, a02, a10, a11, a12, a20, a21, a22 = mul33(
                g00, g01, g02, g10, g11, g12, g20, g21, g22, j00, j01, j02, j10, j11, j12, j20, j21, j22
            )
            GHw[0, wc], GHw[1, wc], GHw[2, wc] = a00, a10, a20
            GHw[0, wc + 1], GHw[1, wc + 1], GHw[2, wc + 1] = a01, a11, a21
            GHw[0, wc + 2], GHw[1, wc + 2], GHw[2, wc + 2] = a02, a12, a22
        elif jt == UNIVERSAL:
            ax1 = link_ax1[k]
            ax2 = link_ax2[k]
            t00, t01, t02, t10, t11, t12, t20, t21, t22 = _axis_matrix(ax1, q[qa])
            r00, r01, r02, r10, r11, r12, r20, r21, r22 = _axis_matrix(ax2, q[qa + 1])
            b0, b1, b2 = ax1[0], ax1[1], ax1[2]
            c0, c1, c2 = ax2[0], ax2[1], ax2[2]
            a2x = t00 * c0 + t01 * c1 + t02 * c2
            a2y = t10 * c0 + t11 * c1 + t12 * c2
            a2z = t20 * c0 + t21 * c1 + t22 * c2
            s = u[ua] * u[ua + 1]
            cw0 = s * (b1 * a2z - b2 * a2y)
            cw1 = s * (b2 * a2x - b0 * a2z)
            cw2 = s * (b0 * a2y - b1 * a2x)
            j00, j01, j02, j10, j11, j12, j20, j21, j22 = mul33(
                t00, t01, t02, t10, t11, t12, t20, t21, t22, r00, r01, r02, r10, r11, r12, r20, r21, r22
            )
            GHw[0, 0] = g00 * b0 + g01 * b1 + g02 * b2
            GHw[1, 0] = g10 * b0 + g11 * b1 + g12 * b2
            GHw[2, 0] = g20 * b0 + g21 * b1 + g22 * b2
            GHw[0, 1] = g00 * a2x + g01 * a2y + g02 * a2z
            GHw[1, 1] = g10 * a2x + g11 * a2y + g12 * a2z
            GHw[2, 1] = g20 * a2x + g21 * a2y + g22 * a2z
            for i in range(3):
                GHv[i, 0] = 0.0
                GHv[i, 1] = 0.0
            a00, a01, a02, a10, a11, a12, a20, a21, a22 = mul33(
                g00, g01, g02, g10, g11, g12, g20, g21, g22, j00, j01, j02, j10, j11, j12, j20, j21, j22
            )
        elif jt == REVOLUTE:
            ax1 = link_ax1[k]
            j00, j01, j02, j10, j11, j12, j20, j21, j22 = _axis_matrix(ax1, q[qa])
            b0, b1, b2 = ax1[0], ax1[1], ax1[2]
            GHw[0, 0] = g00 * b0 + g01 * b1 + g02 * b2
            GHw[1, 0] = g10 * b0 + g11 * b1 + g12 * b2
            GHw[2, 0] = g20 * b0 + g21 * b1 + g22 * b2
            GHv[0, 0] = 0.0
            GHv[1, 0] = 0.0
            GHv[2, 0] = 0.0
            a00, a01, a02, a10, a11, a12, a20, a21, a22 = mul33(
                g00, g01, g02, g10, g11, g12, g20, g21, g22, j00, j01, j02, j10, j11, j12, j20, j21, j22
            )
        else:  # PRISMATIC or FIXED: Rj = identity, so G Rj = G
            if jt == PRISMATIC:
                ax1 = link_ax1[k]
                b0, b1, b2 = ax1[0], ax1[1], ax1[2]
                d0, d1, d2 = b0 * q[qa], b1 * q[qa], b2 * q[qa]
                GHw[0, 0] = 0.0
                GHw[1, 0] = 0.0
                GHw[2, 0] = 0.0
                GHv[0, 0] = g00 * b0 + g01 * b1 + g02 * b2
                GHv[1, 0] = g10 * b0 + g11 * b1 + g12 * b2
                GHv[2, 0] = g20 * b0 + g21 * b1 + g22 * b2
            a00, a01, a02, a10, a11, a12, a20, a21, a22 = g00, g01, g02, g10, g11, g12, g20, g21, g22
        # rho += G d
        rho0 += g00 * d0 + g01 * d1 + g02 * d2
        rho1 += g10 * d0 + g11 * d1 + g12 * d2
        rho2 += g20 * d0 + g21 * d1 + g22 * d2
        # R_k = (G Rj) Rcf^T
        if link_frames_eye[k, 1]:
            k00, k01, k02, k10, k11, k12, k20, k21, k22 = a00, a01, a02, a10, a11, a12, a20, a21, a22
        else:
            c00, c01, c02, c10, c11, c12, c20, c21, c22 = load33(link_Rcf, k)
            k00, k01, k02, k10, k11, k12, k20, k21, k22 = mul33(
                a00, a01, a02, a10, a11, a12, a20, a21, a22, c00, c10, c20, c01, c11, c21, c02, c12, c22
            )
        R[k, 0, 0], R[k, 0, 1], R[k, 0, 2] = k00, k01, k02
        R[k, 1, 0], R[k, 1, 1], R[k, 1, 2] = k10, k11, k12
        R[k, 2, 0], R[k, 2, 1], R[k, 2, 2] = k20, k21, k22
        sc0, sc1, sc2 = link_sc[k, 0], link_sc[k, 1], link_sc[k, 2]
        b0 = k00 * sc0 + k01 * sc1 + k02 * sc2
        b1 = k10 * sc0 + k11 * sc1 + k12 * sc2
        b2 = k20 * sc0 + k21 * sc1 + k22 * sc2
        # relative angular velocity and translation rate (inertial components)
        wr0 = wr1 = wr2 = 0.0
        dd0 = dd1 = dd2 = 0.0
        for j in range(nuj):
            uj = u[ua + j]
            wr0 += GHw[0, j] * uj
            wr1 += GHw[1, j] * uj
            wr2 += GHw[2, j] * uj
            dd0 += GHv[0, j] * uj
            dd1 += GHv[1, j] * uj
            dd2 += GHv[2, j] * uj
        # G c_w, G c_v
        gcw0 = g00 * cw0 + g01 * cw1 + g02 * cw2
        gcw1 = g10 * cw0 + g11 * cw1 + g12 * cw2
        gcw2 = g20 * cw0 + g21 * cw1 + g22 * cw2
        gcv0 = g00 * cv0 + g01 * cv1 + g02 * cv2
        gcv1 = g10 * cv0 + g11 * cv1 + g12 * cv2
        gcv2 = g20 * cv0 + g21 * cv1 + g22 * cv2
        s0 = sup_ptr[k]
        s1 = sup_ptr[k + 1]
        if p >= 0:
            wp0, wp1, wp2 = D_w[p, 0], D_w[p, 1], D_w[p, 2]
            r0 = D_r[p, 0] + rho0 - b0
            r1 = D_r[p, 1] + rho1 - b1
            r2 = D_r[p, 2] + rho2 - b2
            w0 = wp0 + wr0
            w1 = wp1 + wr1
            w2 = wp2 + wr2
            # Omega_k = Omega_p (+ joint columns below); V_k = V_p - [rho x] Omega_p (+ ...)
            for jj in range(sup_ptr[p], sup_ptr[p + 1] if full else sup_ptr[p]):
                c = sup_idx[jj]
                o0, o1, o2 = Om[p, 0, c], Om[p, 1, c], Om[p, 2, c]
                Om[k, 0, c] = o0
                Om[k, 1, c] = o1
                Om[k, 2, c] = o2
                Vp[k, 0, c] = Vp[p, 0, c] - (rho1 * o2 - rho2 * o1)
                Vp[k, 1, c] = Vp[p, 1, c] - (rho2 * o0 - rho0 * o2)
                Vp[k, 2, c] = Vp[p, 2, c] - (rho0 * o1 - rho1 * o0)
            # velocity
            x0 = wp1 * rho2 - wp2 * rho1
            x1 = wp2 * rho0 - wp0 * rho2
            x2 = wp0 * rho1 - wp1 * rho0
            v0 = D_v[p, 0] + x0 + dd0
            v1 = D_v[p, 1] + x1 + dd1
            v2 = D_v[p, 2] + x2 + dd2
            # remainder angular acceleration
            al0 = D_alr[p, 0] + (wp1 * wr2 - wp2 * wr1) + gcw0
            al1 = D_alr[p, 1] + (wp2 * wr0 - wp0 * wr2) + gcw1
            al2 = D_alr[p, 2] + (wp0 * wr1 - wp1 * wr0) + gcw2
            # remainder linear acceleration of the joint point
            ap0, ap1, ap2 = D_alr[p, 0], D_alr[p, 1], D_alr[p, 2]
            ar0 = D_ar[p, 0] + (ap1 * rho2 - ap2 * rho1)
            ar1 = D_ar[p, 1] + (ap2 * rho0 - ap0 * rho2)
            ar2 = D_ar[p, 2] + (ap0 * rho1 - ap1 * rho0)
            ar0 += wp1 * x2 - wp2 * x1
            ar1 += wp2 * x0 - wp0 * x2
            ar2 += wp0 * x1 - wp1 * x0
            ar0 += 2.0 * (wp1 * dd2 - wp2 * dd1) + gcv0
            ar1 += 2.0 * (wp2 * dd0 - wp0 * dd2) + gcv1
            ar2 += 2.0 * (wp0 * dd1 - wp1 * dd0) + gcv2
        else:
            r0, r1, r2 = rho0 - b0, rho1 - b1, rho2 - b2
            w0, w1, w2 = wr0, wr1, wr2
            v0, v1, v2 = dd0, dd1, dd2
            al0, al1, al2 = gcw0, gcw1, gcw2
            ar0, ar1, ar2 = gcv0, gcv1, gcv2
        # joint columns of Omega and V (not in the parent's support: they start from zero)
        for j in range(nuj):
            c = ua + j
            Om[k, 0, c] = 0.0 + GHw[0, j]
            Om[k, 1, c] = 0.0 + GHw[1, j]
            Om[k, 2, c] = 0.0 + GHw[2, j]
            Vp[k, 0, c] = 0.0 + GHv[0, j]
            Vp[k, 1, c] = 0.0 + GHv[1, j]
            Vp[k, 2, c] = 0.0 + GHv[2, j]
        # V_k += [b x] Omega_k ; v_k -= w_k x b
        if b0 != 0.0 or b1 != 0.0 or b2 != 0.0:
            for jj in range(s0 if full else s1 - nuj, s1):  # the joint's own columns come last
                c = sup_idx[jj]
                o0, o1, o2 = Om[k, 0, c], Om[k, 1, c], Om[k, 2, c]
                Vp[k, 0, c] += b1 * o2 - b2 * o1
                Vp[k, 1, c] += b2 * o0 - b0 * o2
                Vp[k, 2, c] += b0 * o1 - b1 * o0
            y0 = w1 * b2 - w2 * b1
            y1 = w2 * b0 - w0 * b2
            y2 = w0 * b1 - w1 * b0
            v0 -= y0
            v1 -= y1
            v2 -= y2
            ar0 -= al1 * b2 - al2 * b1
            ar1 -= al2 * b0 - al0 * b2
            ar2 -= al0 * b1 - al1 * b0
            ar0 -= w1 * y2 - w2 * y1
            ar1 -= w2 * y0 - w0 * y2
            ar2 -= w0 * y1 - w1 * y0
        D_r[k, 0], D_r[k, 1], D_r[k, 2] = r0, r1, r2
        D_w[k, 0], D_w[k, 1], D_w[k, 2] = w0, w1, w2
        D_v[k, 0], D_v[k, 1], D_v[k, 2] = v0, v1, v2
        D_alr[k, 0], D_alr[k, 1], D_alr[k, 2] = al0, al1, al2
        D_ar[k, 0], D_ar[k, 1], D_ar[k, 2] = ar0, ar1, ar2


@kernel(inline="always")
def quaternion_rates(M, x, xdot, gain):
    """qdot for all joints: free/ball quaternion kinematics with norm control, others q' = u."""
    nq = M.nq
    nl = M.link_parent.shape[0]
    for k in range(nl):
        jt = M.link_type[k]
        qa = M.link_qadr[k]
        ua = nq + M.link_uadr[k]
        if jt == FREE:
            for i in range(3):
                xdot[qa + i] = x[ua + i]
            _quat_dot(x, qa + 3, ua + 3, xdot, gain)
        elif jt == BALL:
            _quat_dot(x, qa, ua, xdot, gain)
        elif jt == UNIVERSAL:
            xdot[qa] = x[ua]
            xdot[qa + 1] = x[ua + 1]
        elif jt == REVOLUTE or jt == PRISMATIC:
            xdot[qa] = x[ua]


@kernel
def _quat_dot(x, qa, wa, xdot, gain):
    # qdot = 1/2 q (x) (0, w_C) + gain (1 - |q|^2) q : the second term pulls |q| back to 1
    w, a, b, c = x[qa], x[qa + 1], x[qa + 2], x[qa + 3]
    p, q_, r = x[wa], x[wa + 1], x[wa + 2]
    k = gain * (1.0 - (w * w + a * a + b * b + c * c))
    xdot[qa] = 0.5 * (-a * p - b * q_ - c * r) + k * w
    xdot[qa + 1] = 0.5 * (w * p + b * r - c * q_) + k * a
    xdot[qa + 2] = 0.5 * (w * q_ + c * p - a * r) + k * b
    xdot[qa + 3] = 0.5 * (w * r + a * q_ - b * p) + k * c


@kernel
def normalize_quaternions(M, x):
    """Renormalise every quaternion in x in place (done between steps, not inside the RHS)."""
    nl = M.link_parent.shape[0]
    for k in range(nl):
        jt = M.link_type[k]
        if jt == FREE or jt == BALL:
            qa = M.link_qadr[k] + (3 if jt == FREE else 0)
            n = math.sqrt(x[qa] ** 2 + x[qa + 1] ** 2 + x[qa + 2] ** 2 + x[qa + 3] ** 2)
            for i in range(4):
                x[qa + i] /= n
