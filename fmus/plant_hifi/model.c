/* PlantHiFi: high-fidelity model of the two-wheeled vehicle (docs/hifi_plant.md).
 *
 * Generalised speeds u = [v, w, thd, phd1, phd2]: axle-centre speed along the heading, yaw
 * rate, pitch rate and the two absolute wheel speeds. Wheel 1 is the right wheel (lateral
 * position y1 = -b), wheel 2 the left (y2 = +b), b = track_width / 2. Kane's equations
 * (derivation in docs/hifi_plant.md) give M(theta) u_dot = f(x) + sum_i p_i F_i with the
 * ground friction F_i of wheel i acting on the partial velocities p_i = (1, -y_i, 0, -r) of its
 * contact point; the lateral no-slip constraint is ideal.
 *
 *  - slip = false: the wheels roll, phd_i = (v - w y_i) / r; with B that map,
 *    (B' M B) [vd, wd, thdd]' = B' f, and F_i is the constraint force read back from row phi_i.
 *  - slip = true: F_i = -mu(s_i) tanh(s_i / v_reg) N_i, s_i = v - w y_i - r phd_i (Stribeck
 *    mu(s) = mu_d + (mu_s - mu_d) exp(-(s / v_s)^2)), with the normal force N_i linear in the
 *    accelerations (vertical and roll balance), so the coupled system stays linear in u_dot.
 *  - dc_motor: V_i = V_s clamp(T* / 2 / T_stall), L di/dt = V - R i - k_e_i G w_rel, |i| <=
 *    i_max, output torque G k_t_i i; else the eq 39 modulator per motor, saturated at
 *    torque_max / 2. Motor i's constants are scaled by motor<i>_scale.
 *  - rotor_inertia: J_r = G^2 J_m on the relative angle phi_i - theta (rigid gearbox) or on its
 *    own angle alpha_i (backlash > 0), with a dead band of +-backlash/2 and a mesh spring-damper.
 *  - gear_coulomb: tau_c tanh(w_rel / w_c) against the gearbox's relative motion.
 *  - ground_compliance: the axle height z is a degree of freedom on a spring-damper per wheel
 *    contact, N_c = max(0, -k z - c zd) each (both wheels sink alike: no roll freedom, the roll
 *    balance still splits the load); z = 0 is the unloaded ground, the run starts at the static
 *    sinking -(m_b + 2 m_w) g / (2 k) plus ground_z0. Off: z = 0 and N from the dynamics.
 *
 * Inputs are held over a communication step. The step is integrated in n = ceil(h/max_step)
 * equal sub-steps, at most HIFI_MAX_SUBSTEPS (else fmi2Error): each sub-step first advances the
 * winding currents exactly (linear first-order ODE with the speed held over the sub-step: the
 * electrical time constant L/R, 40 us, is below max_step) and then the mechanics by RK4.
 * Ground contact of the chassis and the 'fallen' latch are as in Plant.
 */
#include <math.h>
#include <string.h>

#include "fmu_glue.h"
#include "fmu_steps.h"

#define PI 3.14159265358979323846
/* Hard bound of sub-steps in one fmi2DoStep (10 s at the default max_step of 0.1 ms). */
#define HIFI_MAX_SUBSTEPS 100000

enum {
    S = 0, PX, PY, PSI, TH, PH1, PH2, AL1, AL2,
    V, W, THD, PHD1, PHD2, ALD1, ALD2,
    TM1, TM2, I1, I2, Z, ZD, N_STATES
};
/* indices into u = [v, w, thd, phd1, phd2, zd]; zd (the axle's vertical speed) moves only
 * with ground_compliance, else its row is left out of every solve */
enum { UV = 0, UW, UTH, UP1, UP2, UZ, NU };

typedef struct {
    double ud[NU];      /* accelerations */
    double F[2];        /* ground friction on wheel i along the heading [N] */
    double N[2];        /* normal force [N] */
    double slip[2];     /* contact-point velocity [m/s] */
    double tau[2];      /* torque of gearbox i on wheel i (reaction on the chassis) [N m] */
    double ald[2];      /* rotor accelerations (backlash) */
    int rest;
} Aux;

static double clamp(double v, double lo, double hi) { return v < lo ? lo : v > hi ? hi : v; }

static double motor_scale(const ModelVariables *p, int i)
{
    return i == 0 ? p->motor1_scale : p->motor2_scale;
}

static int has_backlash(const ModelVariables *p) { return p->backlash > 0.0; }

/* output-referred rotor inertia */
static double rotor_J(const ModelVariables *p)
{
    return p->rotor_inertia * p->gear_ratio * p->gear_ratio;
}

/* gearbox relative speed at the output: rotor (backlash) or wheel relative to the chassis */
static double relative_speed(const ModelVariables *p, const double x[N_STATES], int i)
{
    return has_backlash(p) ? x[ALD1 + i] : x[PHD1 + i] - x[THD];
}

/* Solve A z = r for the n unknowns listed in idx (A is NU x NU, row-major) by Gaussian
 * elimination with partial pivoting; returns 0 on a singular matrix. */
static int solve(const double A[NU][NU], const double r[NU], const int *idx, int n, double z[NU])
{
    double a[NU][NU + 1];
    int i, j, k;
    for (i = 0; i < n; i++) {
        for (j = 0; j < n; j++) a[i][j] = A[idx[i]][idx[j]];
        a[i][n] = r[idx[i]];
    }
    for (k = 0; k < n; k++) {
        int piv = k;
        for (i = k + 1; i < n; i++)
            if (fabs(a[i][k]) > fabs(a[piv][k])) piv = i;
        if (!(fabs(a[piv][k]) > 0.0)) return 0;
        if (piv != k)
            for (j = 0; j <= n; j++) { double t = a[k][j]; a[k][j] = a[piv][j]; a[piv][j] = t; }
        for (i = k + 1; i < n; i++) {
            double f = a[i][k] / a[k][k];
            for (j = k; j <= n; j++) a[i][j] -= f * a[k][j];
        }
    }
    for (i = n - 1; i >= 0; i--) {
        double s = a[i][n];
        for (j = i + 1; j < n; j++) s -= a[i][j] * z[idx[j]];
        z[idx[i]] = s / a[i][i];
    }
    return 1;
}

static int resting_on_ground(const ModelVariables *p, const double x[N_STATES], double thdd)
{
    return p->ground_contact && fabs(x[TH]) >= p->ground_angle &&
           x[TH] * x[THD] >= 0.0 && x[TH] * thdd >= 0.0;
}

static double friction_coefficient(const ModelVariables *p, double s)
{
    const double q = s / p->v_stribeck;
    return (p->mu_dynamic + (p->mu_static - p->mu_dynamic) * exp(-q * q)) * tanh(s / p->v_reg);
}

/* Torques of the gearboxes on the wheels and, with backlash, the rotor accelerations. */
static void gearbox(const ModelVariables *p, const double x[N_STATES], Aux *a)
{
    const double G = p->gear_ratio, Jr = rotor_J(p);
    int i;
    for (i = 0; i < 2; i++) {
        double drive, fric, rel = relative_speed(p, x, i);
        if (p->dc_motor) drive = G * p->k_e * motor_scale(p, i) * x[I1 + i];
        else drive = motor_scale(p, i) * clamp(x[TM1 + i], -0.5 * p->torque_max,
                                                0.5 * p->torque_max);
        fric = p->gear_coulomb > 0.0 ? p->gear_coulomb * tanh(rel / p->gear_friction_velocity)
                                     : 0.0;
        if (!has_backlash(p)) {
            a->tau[i] = drive - fric;
            a->ald[i] = 0.0;
        } else {
            const double hb = 0.5 * p->backlash;
            const double d = x[AL1 + i] - (x[PH1 + i] - x[TH]);
            const double dd = x[ALD1 + i] - (x[PHD1 + i] - x[THD]);
            double e = d > hb ? d - hb : d < -hb ? d + hb : 0.0, t = 0.0;
            if (e != 0.0) {
                t = p->gear_stiffness * e + p->gear_damping * dd;
                if (t * e < 0.0) t = 0.0;  /* the teeth push, they never pull */
            }
            a->tau[i] = t;
            a->ald[i] = (drive - fric - t) / Jr;
        }
    }
}

/* Accelerations, contact forces and the state derivative. */
static void derivatives(const ModelVariables *p, const double x[N_STATES], double cmd, double Fp,
                        double dx[N_STATES], Aux *a)
{
    const double s = sin(x[TH]), c = cos(x[TH]);
    const double b = 0.5 * p->track_width, r = p->r_w, y[2] = {-b, b};
    const double mb = p->m_b, l = p->l, Jr = has_backlash(p) ? 0.0 : rotor_J(p);
    const double k3 = mb * l * l + p->I_roll - p->I_yaw;
    const double v = x[V], w = x[W], thd = x[THD];
    double phd[2] = {x[PHD1], x[PHD2]};
    double M[NU][NU], f[NU], N0[2], nth, nw[2], zr[NU];
    const int comp = p->ground_compliance && !p->rig, nq = comp ? NU : NU - 1;
    /* spring-damper force of one contact (both sink alike), never pulling */
    const double Nc = comp ? fmax(0.0, -p->ground_stiffness * x[Z] - p->ground_damping * x[ZD])
                           : 0.0;
    int i, j;

    memset(M, 0, sizeof M);
    memset(a->ud, 0, sizeof a->ud);
    if (!p->slip && !p->rig)
        for (i = 0; i < 2; i++) phd[i] = (v - w * y[i]) / r;
    {   /* the gearbox sees the rolling wheel speeds */
        double xx[N_STATES];
        memcpy(xx, x, sizeof xx);
        xx[PHD1] = phd[0];
        xx[PHD2] = phd[1];
        gearbox(p, xx, a);
    }
    /* mass matrix (symmetric) */
    M[UV][UV] = mb + 2.0 * p->m_w;
    M[UV][UTH] = M[UTH][UV] = mb * l * c;
    M[UTH][UTH] = p->I_b + mb * l * l + 2.0 * Jr;
    M[UW][UW] = (mb * l * l + p->I_roll) * s * s + p->I_yaw * c * c + 2.0 * p->m_w * b * b +
                2.0 * p->I_wd;
    for (i = 0; i < 2; i++) {
        M[UP1 + i][UP1 + i] = p->I_w + Jr;
        M[UTH][UP1 + i] = M[UP1 + i][UTH] = -Jr;
    }
    /* right-hand side: centripetal/Coriolis, gravity, gearboxes, damping, push */
    f[UV] = mb * l * s * (thd * thd + w * w);
    f[UTH] = k3 * s * c * w * w + mb * p->g * l * s - a->tau[0] - a->tau[1];
    f[UW] = -2.0 * k3 * s * c * thd * w - mb * l * s * v * w;
    for (i = 0; i < 2; i++) f[UP1 + i] = a->tau[i] - (p->rig ? 0.0 : p->b_w * phd[i]);
    /* vertical freedom (ground_compliance): T gains 1/2 m_t zd^2 - m_b l sin(th) thd zd, the
     * potential m_t g z; the ground pushes with both contacts' spring-damper force */
    M[UZ][UZ] = 1.0;
    f[UZ] = 0.0;
    if (comp) {
        M[UZ][UZ] = mb + 2.0 * p->m_w;
        M[UZ][UTH] = M[UTH][UZ] = -mb * l * s;
        f[UZ] = 2.0 * Nc - (mb + 2.0 * p->m_w) * p->g + mb * l * c * thd * thd;
    }
    if (p->push_model == 0) {
        f[UV] += Fp;
        f[UTH] += Fp * l * c;
    } else {
        f[UTH] += Fp * l;
    }
    /* normal forces N_i = N0_i + nth thdd + nw_i wd (vertical and roll balance) */
    {
        const double h = r + l * c;   /* height of the chassis centre of mass */
        const double a2 = v * w + 2.0 * l * c * thd * w;   /* lateral accel. without wd */
        const double dN = (mb * a2 * h + 2.0 * p->m_w * r * v * w) / (2.0 * b);
        const double Nh = comp ? Nc : 0.5 * ((mb + 2.0 * p->m_w) * p->g - mb * l * c * thd * thd);
        N0[0] = Nh + dN;
        N0[1] = Nh - dN;
        nth = comp ? 0.0 : -0.5 * mb * l * s;   /* compliant: the springs carry the load */
        nw[0] = mb * l * s * h / (2.0 * b);
        nw[1] = -nw[0];
    }
    for (i = 0; i < 2; i++) {
        a->slip[i] = (!p->slip || p->rig) ? 0.0 : v - w * y[i] - r * phd[i];
        a->F[i] = 0.0;
    }

    if (p->rig) {
        /* test bench: chassis held, wheels free (1) or blocked (2) */
        for (i = 0; i < 2; i++)
            a->ud[UP1 + i] = p->rig == 1 ? a->tau[i] / (p->I_w + Jr) : 0.0;
        a->rest = 0;
        for (i = 0; i < 2; i++) a->N[i] = 0.0;
    } else if (!p->slip) {
        /* rolling: reduced system B' M B over [v, w, thd] */
        double Mr[NU][NU], fr[NU], Bc[NU][4];
        int idx[4] = {UV, UW, UTH, UZ}, n = comp ? 4 : 3;
        memset(Bc, 0, sizeof Bc);
        memset(Mr, 0, sizeof Mr);
        Bc[UV][0] = 1.0; Bc[UW][1] = 1.0; Bc[UTH][2] = 1.0; Bc[UZ][3] = 1.0;
        for (i = 0; i < 2; i++) { Bc[UP1 + i][0] = 1.0 / r; Bc[UP1 + i][1] = -y[i] / r; }
        for (i = 0; i < n; i++) {
            double sum = 0.0;
            int k, m;
            for (k = 0; k < NU; k++) sum += Bc[k][i] * f[k];
            fr[idx[i]] = sum;
            for (j = 0; j < n; j++) {
                double mij = 0.0;
                for (k = 0; k < NU; k++)
                    for (m = 0; m < NU; m++) mij += Bc[k][i] * M[k][m] * Bc[m][j];
                Mr[idx[i]][idx[j]] = mij;
            }
        }
        if (!solve((const double (*)[NU])Mr, fr, idx, n, zr)) memset(zr, 0, sizeof zr);
        a->rest = resting_on_ground(p, x, zr[UTH]);
        if (a->rest) {
            int idx2[3] = {UV, UW, UZ};
            zr[UTH] = 0.0;
            if (!solve((const double (*)[NU])Mr, fr, idx2, n - 1, zr)) memset(zr, 0, sizeof zr);
        }
        a->ud[UV] = zr[UV];
        a->ud[UW] = zr[UW];
        a->ud[UTH] = zr[UTH];
        a->ud[UZ] = comp ? zr[UZ] : 0.0;
        for (i = 0; i < 2; i++) a->ud[UP1 + i] = (zr[UV] - zr[UW] * y[i]) / r;
        /* constraint force from the wheel row: M_phi u_dot = f_phi - r F */
        for (i = 0; i < 2; i++) {
            double row = 0.0;
            for (j = 0; j < NU; j++) row += M[UP1 + i][j] * a->ud[j];
            a->F[i] = (f[UP1 + i] - row) / r;
        }
    } else {
        /* slip: F_i = -kappa_i N_i, N_i linear in the accelerations */
        double A[NU][NU], rhs[NU], kap[2], pv[2][NU];
        int idx[NU] = {UV, UW, UTH, UP1, UP2, UZ}, idx2[NU - 1] = {UV, UW, UP1, UP2, UZ};
        memcpy(A, M, sizeof A);
        memcpy(rhs, f, sizeof rhs);
        for (i = 0; i < 2; i++) {
            kap[i] = N0[i] > 0.0 ? friction_coefficient(p, a->slip[i]) : 0.0;
            memset(pv[i], 0, sizeof pv[i]);
            pv[i][UV] = 1.0;
            pv[i][UW] = -y[i];
            pv[i][UP1 + i] = -r;
            for (j = 0; j < NU; j++) {
                A[j][UTH] += kap[i] * pv[i][j] * nth;
                A[j][UW] += kap[i] * pv[i][j] * nw[i];
                rhs[j] -= kap[i] * N0[i] * pv[i][j];
            }
        }
        if (!solve((const double (*)[NU])A, rhs, idx, nq, zr)) memset(zr, 0, sizeof zr);
        a->rest = resting_on_ground(p, x, zr[UTH]);
        if (a->rest) {
            zr[UTH] = 0.0;
            if (!solve((const double (*)[NU])A, rhs, idx2, nq - 1, zr)) memset(zr, 0, sizeof zr);
        }
        if (!comp) zr[UZ] = 0.0;
        memcpy(a->ud, zr, sizeof a->ud);
        for (i = 0; i < 2; i++)
            a->F[i] = N0[i] > 0.0 ? -kap[i] * (N0[i] + nth * zr[UTH] + nw[i] * zr[UW]) : 0.0;
    }
    if (!p->rig)
        for (i = 0; i < 2; i++) {
            a->N[i] = N0[i] + nth * a->ud[UTH] + nw[i] * a->ud[UW];
            if (a->N[i] < 0.0) a->N[i] = 0.0;
        }

    memset(dx, 0, sizeof(double) * N_STATES);
    dx[S] = v;
    dx[PX] = v * cos(x[PSI]);
    dx[PY] = v * sin(x[PSI]);
    dx[PSI] = w;
    dx[TH] = a->rest ? 0.0 : thd;
    dx[PH1] = phd[0];
    dx[PH2] = phd[1];
    dx[V] = a->ud[UV];
    dx[W] = a->ud[UW];
    dx[THD] = a->ud[UTH];
    dx[PHD1] = a->ud[UP1];
    dx[PHD2] = a->ud[UP2];
    dx[Z] = comp ? x[ZD] : 0.0;
    dx[ZD] = a->ud[UZ];
    if (has_backlash(p)) {
        dx[AL1] = x[ALD1];
        dx[AL2] = x[ALD2];
        dx[ALD1] = a->ald[0];
        dx[ALD2] = a->ald[1];
    }
    if (!p->dc_motor && p->tau_m > 0.0) {
        dx[TM1] = (0.5 * cmd - x[TM1]) / p->tau_m;
        dx[TM2] = (0.5 * cmd - x[TM2]) / p->tau_m;
    }
}

static void ground_impact(ModelInstance *m)
{
    const ModelVariables *p = &m->v;
    double *x = m->s.x;
    if (!p->ground_contact || fabs(x[TH]) < p->ground_angle) return;
    m->s.fallen = 1;
    x[TH] = x[TH] > 0 ? p->ground_angle : -p->ground_angle;
    if (x[TH] * x[THD] > 0.0) x[THD] = 0.0;
}

/* rolling: the wheel speeds are those of the constraint */
static void enforce_rolling(const ModelVariables *p, double x[N_STATES])
{
    const double b = 0.5 * p->track_width;
    if (p->slip || p->rig) return;
    x[PHD1] = (x[V] + x[W] * b) / p->r_w;
    x[PHD2] = (x[V] - x[W] * b) / p->r_w;
}

static void rk4(const ModelVariables *p, double x[N_STATES], double cmd, double F, double h)
{
    double k1[N_STATES], k2[N_STATES], k3[N_STATES], k4[N_STATES], y[N_STATES];
    Aux a;
    int i;
    derivatives(p, x, cmd, F, k1, &a);
    for (i = 0; i < N_STATES; i++) y[i] = x[i] + 0.5 * h * k1[i];
    derivatives(p, y, cmd, F, k2, &a);
    for (i = 0; i < N_STATES; i++) y[i] = x[i] + 0.5 * h * k2[i];
    derivatives(p, y, cmd, F, k3, &a);
    for (i = 0; i < N_STATES; i++) y[i] = x[i] + h * k3[i];
    derivatives(p, y, cmd, F, k4, &a);
    for (i = 0; i < N_STATES; i++) x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    enforce_rolling(p, x);
}

/* H-bridge voltage and winding currents over one sub-step dt (exact for a held speed). */
static void advance_currents(const ModelVariables *p, double x[N_STATES], double cmd, double dt)
{
    const double G = p->gear_ratio;
    const double stall = G * p->k_e * p->supply_voltage / p->resistance;  /* nominal, per motor */
    const double V = p->supply_voltage * clamp(0.5 * cmd / stall, -1.0, 1.0);
    int i;
    if (!p->dc_motor) return;
    for (i = 0; i < 2; i++) {
        const double ke = p->k_e * motor_scale(p, i);
        const double iss = (V - ke * G * relative_speed(p, x, i)) / p->resistance;
        double cur = x[I1 + i];
        cur = p->inductance > 0.0 ? iss + (cur - iss) * exp(-p->resistance * dt / p->inductance)
                                  : iss;
        x[I1 + i] = clamp(cur, -p->current_limit, p->current_limit);
    }
}

static fmi2Status check_parameters(ModelInstance *m)
{
    const ModelVariables *p = &m->v;
    const char *bad = NULL;
    /* each parameter's own range is declared in spec.py and enforced by the glue at
     * fmi2SetReal/fmi2SetInteger; here only what relates several */
    if (!(p->I_yaw + 2.0 * p->I_wd + p->m_w > 0)) bad = "the yaw inertia must be > 0";
    else if (p->slip && !(p->mu_static > 0 && p->mu_dynamic > 0 && p->v_stribeck > 0 &&
                          p->v_reg > 0))
        bad = "slip needs mu_static, mu_dynamic, v_stribeck and v_reg > 0";
    else if (p->slip && p->mu_dynamic > p->mu_static) bad = "mu_dynamic must be <= mu_static";
    else if (p->dc_motor && !(p->supply_voltage > 0 && p->k_e > 0 && p->resistance > 0 &&
                              p->inductance >= 0 && p->current_limit > 0))
        bad = "dc_motor needs supply_voltage, k_e, resistance, current_limit > 0, inductance >= 0";
    else if (p->gear_coulomb > 0 && !(p->gear_friction_velocity > 0))
        bad = "gear_coulomb needs gear_friction_velocity > 0";
    else if (p->backlash > 0 && !(p->rotor_inertia > 0))
        bad = "backlash needs rotor_inertia > 0 (the rotor is a body of its own)";
    else if (p->backlash > 0 && !(p->gear_stiffness > 0 && p->gear_damping >= 0))
        bad = "backlash needs gear_stiffness > 0 and gear_damping >= 0";
    else if (p->rig && !(p->I_w + rotor_J(p) > 0)) bad = "the bench needs I_w > 0";
    else if (p->ground_compliance && !(p->ground_stiffness > 0 && p->ground_damping >= 0))
        bad = "ground_compliance needs ground_stiffness > 0 and ground_damping >= 0";
    if (bad) {
        fmu_log(m, fmi2Error, "PlantHiFi parameters: %s", bad);
        return fmi2Error;
    }
    return fmi2OK;
}

fmi2Status model_init(ModelInstance *m)
{
    const ModelVariables *p = &m->v;
    double *x = m->s.x;
    int i;
    if (check_parameters(m) != fmi2OK) return fmi2Error;
    memset(x, 0, sizeof(double) * N_STATES);
    x[S] = p->x_t0;
    x[PX] = p->x_t0;
    x[TH] = p->theta0;
    if (!p->rig) {
        x[V] = p->x_t_dot0;
        x[W] = p->yaw_rate0;
        x[THD] = p->theta_dot0;
    }
    x[PH1] = x[PH2] = p->x_t0 / p->r_w;
    x[PHD1] = (x[V] + x[W] * 0.5 * p->track_width) / p->r_w;
    x[PHD2] = (x[V] - x[W] * 0.5 * p->track_width) / p->r_w;
    for (i = 0; i < 2; i++) {
        /* the rotor starts in the middle of the play */
        x[AL1 + i] = x[PH1 + i] - x[TH];
        x[ALD1 + i] = x[PHD1 + i] - x[THD];
        x[TM1 + i] = 0.5 * p->T_m0;
    }
    if (p->ground_compliance && !p->rig)   /* at rest on the springs, plus the offset */
        x[Z] = -(p->m_b + 2.0 * p->m_w) * p->g / (2.0 * p->ground_stiffness) + p->ground_z0;
    m->s.u_cmd = p->torque_cmd;
    m->s.u_push = p->push_force;
    m->s.fallen = 0;
    ground_impact(m);
    return fmi2OK;
}

fmi2Status model_step(ModelInstance *m, fmi2Real t, fmi2Real h)
{
    const ModelVariables *p = &m->v;
    double dt;
    long n, i;
    (void)t;
    if (!isfinite(p->torque_cmd) || !isfinite(p->push_force)) {
        fmu_log(m, fmi2Error, "PlantHiFi: inputs torque_cmd and push_force must be finite");
        return fmi2Error;
    }
    m->s.u_cmd = p->torque_cmd;
    m->s.u_push = p->push_force;
    if (!p->dc_motor && !(p->tau_m > 0.0))   /* ideal actuator */
        m->s.x[TM1] = m->s.x[TM2] = 0.5 * p->torque_cmd;
    n = substep_count(m, "PlantHiFi", h, p->max_step, HIFI_MAX_SUBSTEPS);
    if (n == 0) return fmi2Error;
    dt = h / (double)n;
    for (i = 0; i < n; i++) {
        advance_currents(p, m->s.x, m->s.u_cmd, dt);
        rk4(p, m->s.x, m->s.u_cmd, m->s.u_push, dt);
        ground_impact(m);
    }
    return states_finite(m, "PlantHiFi", m->s.x, N_STATES);
}

void model_outputs(ModelInstance *m)
{
    ModelVariables *p = &m->v;
    const double *x = m->s.x;
    double dx[N_STATES];
    const double s = sin(x[TH]), c = cos(x[TH]), d = p->imu_distance, G = p->gear_ratio;
    double ax_world, az_world, rel[2], ma[2];
    Aux a;
    int i;

    derivatives(p, x, m->s.u_cmd, m->s.u_push, dx, &a);
    p->x_t = x[S];
    p->theta = x[TH];
    p->x_t_dot = x[V];
    p->theta_dot = x[THD];
    p->pos_x = x[PX];
    p->pos_y = x[PY];
    p->heading = x[PSI];
    p->yaw_rate = x[W];
    p->rotor_angle_1 = has_backlash(p) ? x[AL1] : x[PH1] - x[TH];
    p->rotor_angle_2 = has_backlash(p) ? x[AL2] : x[PH2] - x[TH];
    p->rotor_speed_1 = relative_speed(p, x, 0);
    p->rotor_speed_2 = relative_speed(p, x, 1);
    p->T_m1 = x[TM1];
    p->T_m2 = x[TM2];
    p->der_x_t = dx[S];
    p->der_theta = dx[TH];
    p->der_x_t_dot = dx[V];
    p->der_theta_dot = dx[THD];
    for (i = 0; i < 2; i++) {
        rel[i] = relative_speed(p, x, i);
        ma[i] = G * (i == 0 ? p->rotor_angle_1 : p->rotor_angle_2);
    }
    p->wheel_angle_1 = x[PH1];
    p->wheel_angle_2 = x[PH2];
    p->wheel_speed_1 = x[PHD1];
    p->wheel_speed_2 = x[PHD2];
    p->motor_angle_1 = ma[0];
    p->motor_angle_2 = ma[1];
    p->motor_current_1 = p->dc_motor ? x[I1] : 0.0;
    p->motor_current_2 = p->dc_motor ? x[I2] : 0.0;
    p->wheel_torque_1 = a.tau[0];
    p->wheel_torque_2 = a.tau[1];
    p->normal_force_1 = a.N[0];
    p->normal_force_2 = a.N[1];
    p->traction_1 = a.F[0];
    p->traction_2 = a.F[1];
    p->slip_velocity_1 = a.slip[0];
    p->slip_velocity_2 = a.slip[1];
    p->friction_use_1 = a.N[0] > 0.0 && p->mu_static > 0.0 ?
                        fabs(a.F[0]) / (p->mu_static * a.N[0]) : 0.0;
    p->friction_use_2 = a.N[1] > 0.0 && p->mu_static > 0.0 ?
                        fabs(a.F[1]) / (p->mu_static * a.N[1]) : 0.0;

    p->wheel_angle = 0.5 * (x[PH1] + x[PH2]);
    p->wheel_speed = 0.5 * (x[PHD1] + x[PHD2]);
    p->wheel_speed_rpm = p->wheel_speed * 60.0 / (2.0 * PI);
    /* eq 63: the controller sees the mean of the two encoders */
    p->motor_angle = 0.5 * (ma[0] + ma[1]);
    p->motor_speed = 0.5 * G * (rel[0] + rel[1]);
    {   /* the faster gearbox output, relative to the chassis */
        const double g1 = x[PHD1] - x[THD], g2 = x[PHD2] - x[THD];
        p->gearbox_speed_rpm = (fabs(g1) >= fabs(g2) ? g1 : g2) * 60.0 / (2.0 * PI);
    }
    p->torque = a.tau[0] + a.tau[1];
    p->imu_omega = x[THD];
    /* IMU at axle + d (sin th e1 + cos th e3) in the yawing frame; specific force = a - g */
    ax_world = dx[V] + d * (c * dx[THD] - s * x[THD] * x[THD] - s * x[W] * x[W]);
    az_world = dx[ZD] - d * (s * dx[THD] + c * x[THD] * x[THD]) + p->g;
    p->imu_ax = ax_world * c - az_world * s;
    p->imu_az = ax_world * s + az_world * c;
    p->fallen = m->s.fallen ? fmi2True : fmi2False;
    p->axle_height = x[Z];
    p->axle_vertical_speed = x[ZD];
}
