/* Sensors: encoder (paper eqs 30-31), gyro (eq 34) and accelerometer (section IV-C).
 *
 * Sampling: readings are taken at t0 + k sample_period. Sample 0 (at the start time) is taken
 * in initialization mode, on the inputs at t0 that the master resolves there, and committed
 * (its noise draws are consumed, its encoder count is the one later samples hold).
 * fmi2DoStep(t, h) then takes every sample instant in (t, t + h] on the inputs set before
 * the step, held over the step, and holds the last reading: under Gauss-Seidel (plant before
 * sensors) those are the plant's outputs at t + h, so each sample reads the plant at its own
 * instant; under Jacobi they are the outputs at t, one step old (the scheme's delay). The
 * Controller samples the same way. (Sample 0 used to be a preview that the first doStep
 * took again from the inputs then present: under Gauss-Seidel the reading at t0 + h repeated
 * the noise of the reading at t0 and every later reading used the previous instant's draw.)
 *
 * Noise: xoshiro256** (Blackman and Vigna) seeded through splitmix64, normal deviates by the
 * Marsaglia polar method; the generator state is part of the FMU state. Per sample the
 * deviates are drawn in a fixed order (gyro, accel x, accel z), so the same seed gives the
 * same readings bit for bit, whatever the communication step.
 */
#include <math.h>

#include "fmu_glue.h"
#include "fmu_steps.h"

#define PI 3.14159265358979323846
enum { OUT_COUNTS = 0, OUT_GYRO = 1, OUT_AX = 2, OUT_AZ = 3 };

/* ---- random numbers ------------------------------------------------------------------- */
static uint64_t splitmix64(uint64_t *x)
{
    uint64_t z = (*x += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}

static uint64_t rotl(uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }

static uint64_t xoshiro_next(uint64_t s[4])
{
    const uint64_t result = rotl(s[1] * 5, 7) * 9;
    const uint64_t t = s[1] << 17;
    s[2] ^= s[0];
    s[3] ^= s[1];
    s[1] ^= s[2];
    s[0] ^= s[3];
    s[2] ^= t;
    s[3] = rotl(s[3], 45);
    return result;
}

static void seed_rng(ModelInternal *s, fmi2Integer seed)
{
    uint64_t x = (uint64_t)(int64_t)seed;
    int i;
    for (i = 0; i < 4; i++) s->rng[i] = splitmix64(&x);
    s->has_spare = 0;
    s->spare = 0.0;
}

/* uniform in [0, 1) with 53 random bits */
static double uniform(ModelInternal *s) { return (double)(xoshiro_next(s->rng) >> 11) * 0x1.0p-53; }

static double normal(ModelInternal *s)
{
    double u, v, r2, f;
    if (s->has_spare) {
        s->has_spare = 0;
        return s->spare;
    }
    do {
        u = 2.0 * uniform(s) - 1.0;
        v = 2.0 * uniform(s) - 1.0;
        r2 = u * u + v * v;
    } while (r2 >= 1.0 || r2 == 0.0);
    f = sqrt(-2.0 * log(r2) / r2);
    s->spare = v * f;
    s->has_spare = 1;
    return u * f;
}

/* ---- sensor models -------------------------------------------------------------------- */
/* int16 register: round to nearest LSB, saturate at full scale and at the int16 range. */
static fmi2Integer to_int16(double value, double sensitivity, double full_scale)
{
    double fs = floor(full_scale * sensitivity + 0.5);
    double hi = fs < 32767.0 ? fs : 32767.0;
    double lo = -fs > -32768.0 ? -fs : -32768.0;
    double lsb = value * sensitivity;
    if (lsb > hi) lsb = hi;
    if (lsb < lo) lsb = lo;
    return (fmi2Integer)round(lsb);  /* round half away from zero */
}

/* eq 31: floor when turning forward, ceil when turning backward, hold when still. */
static int32_t encoder(const ModelVariables *p, ModelInternal *s)
{
    double q = p->motor_angle / p->encoder_resolution, c;
    if (p->motor_speed > 0.0) c = floor(q);
    else if (p->motor_speed < 0.0) c = ceil(q);
    else if (s->has_count) return s->count;
    else c = round(q);
    if (c > 2147483647.0) c = 2147483647.0;
    if (c < -2147483648.0) c = -2147483648.0;
    s->count = (int32_t)c;
    s->has_count = 1;
    return s->count;
}

/* Advance the gyro's mode H(s) = wn^2 / (s^2 + 2 zeta wn s + wn^2) (eq 34) by dt with the
 * input u held: exact, e(dt) = expm(A dt) e(0) for the error e = [x - u, x_dot]. */
static void gyro_mode(const ModelVariables *p, ModelInternal *s, double u, double dt)
{
    const double wn = 2.0 * PI * p->gyro_natural_frequency, z = p->gyro_damping;
    const double sigma = z * wn, wd2 = wn * wn * (1.0 - z * z);
    double ec, es;  /* exp(-sigma dt) * cos-like and sin-like / wd terms */
    double e0 = s->filt[0] - u, e1 = s->filt[1];
    if (dt <= 0.0) return;
    if (wd2 > 0.0) {
        const double wd = sqrt(wd2), E = exp(-sigma * dt);
        ec = E * cos(wd * dt);
        es = E * sin(wd * dt) / wd;
    } else if (wd2 < 0.0) {
        /* over-damped: combine the exponentials so nothing overflows */
        const double wd = sqrt(-wd2), a = exp((-sigma + wd) * dt), b = exp((-sigma - wd) * dt);
        ec = 0.5 * (a + b);
        es = 0.5 * (a - b) / wd;
    } else {
        const double E = exp(-sigma * dt);
        ec = E;
        es = E * dt;
    }
    s->filt[0] = u + (ec + sigma * es) * e0 + es * e1;
    s->filt[1] = -wn * wn * es * e0 + (ec - sigma * es) * e1;
}

static void take_sample(const ModelVariables *p, ModelInternal *s, double ts)
{
    const double fs = 1.0 / p->sample_period;
    const double band = 0.5 * fs;  /* Nyquist band of the sample rate */
    double rate = p->imu_omega, ax = p->imu_ax + p->accel_bias_x, az = p->imu_az + p->accel_bias_z;
    if (p->gyro_dynamics) {
        gyro_mode(p, s, p->imu_omega, ts - s->filt_time);
        s->filt_time = ts;
        rate = s->filt[0];
    }
    rate += p->gyro_bias;
    if (p->noise) {
        rate += p->gyro_noise_density * sqrt(band) * normal(s);
        ax += p->accel_noise_density * sqrt(band) * normal(s);
        az += p->accel_noise_density * sqrt(band) * normal(s);
    }
    s->out[OUT_COUNTS] = encoder(p, s);
    s->out[OUT_GYRO] = to_int16(rate, p->gyro_sensitivity, p->gyro_full_scale);
    s->out[OUT_AX] = to_int16(ax, p->accel_sensitivity, p->accel_full_scale);
    s->out[OUT_AZ] = to_int16(az, p->accel_sensitivity, p->accel_full_scale);
}

static fmi2Status check(ModelInstance *m)
{
    const ModelVariables *p = &m->v;
    const char *bad = NULL;
    /* the parameters' ranges (sample_period > 0, ...) are declared in spec.py and enforced by
     * the glue at fmi2SetReal/fmi2SetInteger; inputs have no declared range, only this */
    if (!(isfinite(p->motor_angle) && isfinite(p->motor_speed) && isfinite(p->imu_omega) &&
               isfinite(p->imu_ax) && isfinite(p->imu_az)))
        bad = "inputs must be finite";
    if (bad) {
        fmu_log(m, fmi2Error, "Sensors: %s", bad);
        return fmi2Error;
    }
    return fmi2OK;
}

fmi2Status model_init(ModelInstance *m)
{
    if (check(m) != fmi2OK) return fmi2Error;
    /* idempotent: every call starts again from the seed with the inputs as they are now */
    seed_rng(&m->s, m->v.seed);
    m->s.next_k = 0;
    m->s.count = 0;
    m->s.has_count = 0;
    m->s.filt[0] = m->v.imu_omega;  /* the mode starts settled on the initial rate */
    m->s.filt[1] = 0.0;
    m->s.filt_time = m->start_time;
    take_sample(&m->v, &m->s, m->start_time);
    m->s.next_k = 1;
    return fmi2OK;
}

fmi2Status model_step(ModelInstance *m, fmi2Real t, fmi2Real h)
{
    const ModelVariables *p = &m->v;
    ModelInternal *s = &m->s;
    const double Ts = p->sample_period;
    double ts;
    if (check(m) != fmi2OK) return fmi2Error;
    if (!samples_within_bound(m, "Sensors", "sample_period", Ts, s->next_k, t, h))
        return fmi2Error;
    while (sample_due(m, Ts, s->next_k, t + h, &ts)) {
        take_sample(p, s, ts);
        s->next_k++;
    }
    if (p->gyro_dynamics) {
        gyro_mode(p, s, p->imu_omega, t + h - s->filt_time);
        s->filt_time = t + h;
    }
    return fmi2OK;
}

void model_outputs(ModelInstance *m)
{
    m->v.encoder_counts = m->s.out[OUT_COUNTS];
    m->v.gyro_raw = m->s.out[OUT_GYRO];
    m->v.accel_x_raw = m->s.out[OUT_AX];
    m->v.accel_z_raw = m->s.out[OUT_AZ];
}
