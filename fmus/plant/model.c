/* Plant: nonlinear model of the self-balancing vehicle (paper eqs 14-21, 39).
 *
 * State x = [x_t, theta, x_t_dot, theta_dot, T_m]. Mass matrix E(q) (eq 16) and the
 * right-hand side H_T u - h(q, q_dot) (eqs 17, 18) with the damping of n_motors wheels:
 *   Q_x     = T_w / r_w + m_b l theta_dot^2 sin(theta) - n b_w / r_w^2 x_t_dot (+ F)
 *   Q_theta = -T_w + m_b g l sin(theta)                                  (+ F l cos(theta))
 * The modulator (eq 39) is dT_m/dt = (T* - T_m) / tau_m; the wheels receive
 * T_w = clamp(T_m, -torque_max, torque_max). The push F enters either as a horizontal force
 * at the centre of mass (push_model 0, virtual work of F on x_cm = x_t + l sin(theta)) or as
 * the paper's pivot torque T_d = F l (push_model 1).
 *
 * Inputs are held over a communication step (their values at its start); the step is
 * integrated with classical RK4 in n = ceil(h / max_step) equal sub-steps, so the state lands
 * exactly on the communication point.
 *
 * Ground: with ground_contact, when |theta| reaches ground_angle the chassis hits the ground
 * inelastically (theta clamped, theta_dot = 0), 'fallen' latches, and while resting there the
 * tilt is held unless the dynamics lift the chassis off the ground.
 */
#include <math.h>

#include "fmu_glue.h"
#include "fmu_steps.h"

#define PI 3.14159265358979323846

enum { X = 0, TH = 1, XD = 2, THD = 3, TM = 4, N_STATES = 5 };

static double clamp(double v, double lo, double hi) { return v < lo ? lo : v > hi ? hi : v; }

static double wheel_torque(const ModelVariables *p, double T_m)
{
    return clamp(T_m, -p->torque_max, p->torque_max);
}

static int resting_on_ground(const ModelVariables *p, const double x[N_STATES], double thdd)
{
    /* on (or beyond) the ground and not being lifted off it */
    return p->ground_contact && fabs(x[TH]) >= p->ground_angle &&
           x[TH] * x[THD] >= 0.0 && x[TH] * thdd >= 0.0;
}

/* x_dot = f(x, u) of eq 21 extended with the modulator state. */
static void derivatives(const ModelVariables *p, const double x[N_STATES], double cmd, double F,
                        double dx[N_STATES])
{
    const double s = sin(x[TH]), c = cos(x[TH]);
    const double n = p->n_motors;
    const double m_eq = p->m_b + n * (p->m_w + p->I_w / (p->r_w * p->r_w));
    const double I_eq = p->I_b + p->m_b * p->l * p->l;
    const double e12 = p->m_b * p->l * c;
    const double T_w = wheel_torque(p, x[TM]);
    double q1 = T_w / p->r_w + p->m_b * p->l * x[THD] * x[THD] * s
                - n * p->b_w / (p->r_w * p->r_w) * x[XD];
    double q2 = -T_w + p->m_b * p->g * p->l * s;
    double det, xdd, thdd;
    int rest;
    if (p->push_model == 0) {
        q1 += F;
        q2 += F * p->l * c;
    } else {
        q2 += F * p->l;
    }
    det = m_eq * I_eq - e12 * e12;
    xdd = (I_eq * q1 - e12 * q2) / det;
    thdd = (m_eq * q2 - e12 * q1) / det;
    rest = resting_on_ground(p, x, thdd);
    if (rest) {
        /* theta held by the ground: only the translation moves */
        thdd = 0.0;
        xdd = q1 / m_eq;
    }
    dx[X] = x[XD];
    dx[TH] = rest ? 0.0 : x[THD];
    dx[XD] = xdd;
    dx[THD] = thdd;
    dx[TM] = p->tau_m > 0.0 ? (cmd - x[TM]) / p->tau_m : 0.0;
}

static void ground_impact(ModelInstance *m)
{
    const ModelVariables *p = &m->v;
    double *x = m->s.x;
    if (!p->ground_contact || fabs(x[TH]) < p->ground_angle) return;
    m->s.fallen = 1;
    x[TH] = x[TH] > 0 ? p->ground_angle : -p->ground_angle;
    if (x[TH] * x[THD] > 0.0) x[THD] = 0.0;  /* inelastic: the ground stops the fall */
}

static void rk4(const ModelVariables *p, double x[N_STATES], double cmd, double F, double h)
{
    double k1[N_STATES], k2[N_STATES], k3[N_STATES], k4[N_STATES], y[N_STATES];
    int i;
    derivatives(p, x, cmd, F, k1);
    for (i = 0; i < N_STATES; i++) y[i] = x[i] + 0.5 * h * k1[i];
    derivatives(p, y, cmd, F, k2);
    for (i = 0; i < N_STATES; i++) y[i] = x[i] + 0.5 * h * k2[i];
    derivatives(p, y, cmd, F, k3);
    for (i = 0; i < N_STATES; i++) y[i] = x[i] + h * k3[i];
    derivatives(p, y, cmd, F, k4);
    for (i = 0; i < N_STATES; i++) x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
}

/* Each parameter's own range (r_w > 0, push_model 0..1, ...) is declared in spec.py and
 * enforced by the glue at fmi2SetReal/fmi2SetInteger; here only what relates several. */
static fmi2Status check_parameters(ModelInstance *m)
{
    const ModelVariables *p = &m->v;
    const char *bad = NULL;
    if (!(p->I_b + p->m_b * p->l * p->l > 0)) bad = "I_b + m_b l^2 must be > 0";
    if (bad) {
        fmu_log(m, fmi2Error, "Plant parameters: %s", bad);
        return fmi2Error;
    }
    return fmi2OK;
}

fmi2Status model_init(ModelInstance *m)
{
    const ModelVariables *p = &m->v;
    if (check_parameters(m) != fmi2OK) return fmi2Error;
    m->s.x[X] = p->x_t0;
    m->s.x[TH] = p->theta0;
    m->s.x[XD] = p->x_t_dot0;
    m->s.x[THD] = p->theta_dot0;
    m->s.x[TM] = p->T_m0;
    m->s.u_cmd = p->torque_cmd;
    m->s.u_push = p->push_force;
    m->s.fallen = 0;
    ground_impact(m);
    return fmi2OK;
}

/* Work per fmi2DoStep is bounded: a step needing more RK4 sub-steps is refused with
 * fmi2Error (about 0.1 s of CPU at the bound), so no parameter or step size can hang the
 * importer. Documented in README.md (FMUs). */
#define PLANT_MAX_SUBSTEPS 1000000

fmi2Status model_step(ModelInstance *m, fmi2Real t, fmi2Real h)
{
    const ModelVariables *p = &m->v;
    double dt;
    long n, i;
    (void)t;
    if (!isfinite(p->torque_cmd) || !isfinite(p->push_force)) {
        fmu_log(m, fmi2Error, "Plant: inputs torque_cmd and push_force must be finite");
        return fmi2Error;
    }
    m->s.u_cmd = p->torque_cmd;
    m->s.u_push = p->push_force;
    if (!(p->tau_m > 0.0)) m->s.x[TM] = p->torque_cmd;  /* ideal actuator */
    n = substep_count(m, "Plant", h, p->max_step, PLANT_MAX_SUBSTEPS);
    if (n == 0) return fmi2Error;
    dt = h / (double)n;
    for (i = 0; i < n; i++) {
        rk4(p, m->s.x, m->s.u_cmd, m->s.u_push, dt);
        ground_impact(m);
    }
    return states_finite(m, "Plant", m->s.x, N_STATES);
}

void model_outputs(ModelInstance *m)
{
    ModelVariables *p = &m->v;
    const double *x = m->s.x;
    double dx[N_STATES];
    const double s = sin(x[TH]), c = cos(x[TH]), d = p->imu_distance;
    double ax_world, az_world;

    derivatives(p, x, m->s.u_cmd, m->s.u_push, dx);
    p->x_t = x[X];
    p->theta = x[TH];
    p->x_t_dot = x[XD];
    p->theta_dot = x[THD];
    p->T_m = x[TM];
    p->der_x_t = dx[X];
    p->der_theta = dx[TH];
    p->der_x_t_dot = dx[XD];
    p->der_theta_dot = dx[THD];
    p->der_T_m = dx[TM];
    p->wheel_angle = x[X] / p->r_w;
    p->wheel_speed = x[XD] / p->r_w;
    p->wheel_speed_rpm = p->wheel_speed * 60.0 / (2.0 * PI);
    /* encoder stator is on the chassis: it sees the wheel relative to the chassis */
    p->motor_angle = p->gear_ratio * (x[X] / p->r_w - x[TH]);
    p->motor_speed = p->gear_ratio * (x[XD] / p->r_w - x[THD]);
    /* the motor's speed limit is at the gearbox output, which turns with the chassis */
    p->gearbox_speed_rpm = (x[XD] / p->r_w - x[THD]) * 60.0 / (2.0 * PI);
    p->torque = wheel_torque(p, x[TM]);
    p->imu_omega = x[THD];
    /* IMU at p = (x_t + d sin th, r_w + d cos th); specific force = p_ddot - gravity */
    ax_world = dx[XD] + d * (c * dx[THD] - s * x[THD] * x[THD]);
    az_world = -d * (s * dx[THD] + c * x[THD] * x[THD]) + p->g;
    p->imu_ax = ax_world * c - az_world * s;
    p->imu_az = ax_world * s + az_world * c;
    p->fallen = m->s.fallen ? fmi2True : fmi2False;
}
