/* Plain C references for benchmarks/kinematics.py (built with gcc -O2, timed inside C in CPU time).
 *
 * fk_newton: point-to-point forward kinematics by Newton on the twist: J = [u, (R p) x u], one
 *   Gaussian elimination with partial pivoting per step, t += dt, R <- exp([dphi]x) R; stops when
 *   max |l(x) - l| <= tol. Angles Rz(a) Ry(b) Rx(c) are read from R once at the end.
 * ik_loop: |t + R p_i - b_i| for each pose, one thread, the scalar formula.
 * Both return nanoseconds of CPU time per item.
 */
#include <math.h>
#include <time.h>

static double now_ns(void) {
    struct timespec t;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
    return t.tv_sec * 1e9 + t.tv_nsec;
}

static void rotation(double a, double b, double c, double R[3][3]) {
    double ca = cos(a), sa = sin(a), cb = cos(b), sb = sin(b), cc = cos(c), sc = sin(c);
    R[0][0] = ca * cb; R[0][1] = ca * sb * sc - sa * cc; R[0][2] = ca * sb * cc + sa * sc;
    R[1][0] = sa * cb; R[1][1] = sa * sb * sc + ca * cc; R[1][2] = sa * sb * cc - ca * sc;
    R[2][0] = -sb;     R[2][1] = cb * sc;                R[2][2] = cb * cc;
}

/* lengths, unit vectors and arms R p_i at (t, R) */
static void bands(const double t[3], double R[3][3], const double *b, const double *p,
                  double len[6], double u[6][3], double arm[6][3]) {
    for (int i = 0; i < 6; i++) {
        double d[3];
        for (int k = 0; k < 3; k++) {
            arm[i][k] = R[k][0] * p[3 * i] + R[k][1] * p[3 * i + 1] + R[k][2] * p[3 * i + 2];
            d[k] = t[k] + arm[i][k] - b[3 * i + k];
        }
        len[i] = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
        for (int k = 0; k < 3; k++) u[i][k] = d[k] / len[i];
    }
}

/* solves A x = y in place (x into y); returns 0 if singular */
static int solve6(double A[6][6], double y[6]) {
    for (int c = 0; c < 6; c++) {
        int piv = c;
        for (int r = c + 1; r < 6; r++) if (fabs(A[r][c]) > fabs(A[piv][c])) piv = r;
        if (A[piv][c] == 0.0) return 0;
        if (piv != c) {
            for (int k = 0; k < 6; k++) { double s = A[c][k]; A[c][k] = A[piv][k]; A[piv][k] = s; }
            double s = y[c]; y[c] = y[piv]; y[piv] = s;
        }
        for (int r = c + 1; r < 6; r++) {
            double f = A[r][c] / A[c][c];
            for (int k = c; k < 6; k++) A[r][k] -= f * A[c][k];
            y[r] -= f * y[c];
        }
    }
    for (int r = 5; r >= 0; r--) {
        double s = y[r];
        for (int k = r + 1; k < 6; k++) s -= A[r][k] * y[k];
        y[r] = s / A[r][r];
    }
    return 1;
}

double fk_newton(int n, const double *L, const double *guess, const double *b, const double *p,
                 double *out, int *iters, double tol) {
    double t0 = now_ns();
    for (int j = 0; j < n; j++) {
        const double *g = guess + 6 * j;
        double t[3] = {g[0], g[1], g[2]}, R[3][3], len[6], u[6][3], arm[6][3];
        rotation(g[3], g[4], g[5], R);
        int it = 0;
        for (; it < 30; it++) {
            bands(t, R, b, p, len, u, arm);
            double worst = 0.0, e[6], J[6][6];
            for (int i = 0; i < 6; i++) {
                e[i] = L[6 * j + i] - len[i];
                if (fabs(e[i]) > worst) worst = fabs(e[i]);
            }
            if (worst <= tol) break;
            for (int i = 0; i < 6; i++) {
                J[i][0] = u[i][0]; J[i][1] = u[i][1]; J[i][2] = u[i][2];
                J[i][3] = arm[i][1] * u[i][2] - arm[i][2] * u[i][1];
                J[i][4] = arm[i][2] * u[i][0] - arm[i][0] * u[i][2];
                J[i][5] = arm[i][0] * u[i][1] - arm[i][1] * u[i][0];
            }
            if (!solve6(J, e)) break;
            for (int k = 0; k < 3; k++) t[k] += e[k];
            double wx = e[3], wy = e[4], wz = e[5], th2 = wx * wx + wy * wy + wz * wz;
            double s = 1.0 - th2 / 6.0, c = 0.5 - th2 / 24.0;
            if (th2 > 1e-16) { double th = sqrt(th2); s = sin(th) / th; c = (1.0 - cos(th)) / th2; }
            double D[3][3] = {{1 - c * (wy * wy + wz * wz), -s * wz + c * wx * wy, s * wy + c * wx * wz},
                              {s * wz + c * wx * wy, 1 - c * (wx * wx + wz * wz), -s * wx + c * wy * wz},
                              {-s * wy + c * wx * wz, s * wx + c * wy * wz, 1 - c * (wx * wx + wy * wy)}};
            double N[3][3];
            for (int r = 0; r < 3; r++)
                for (int q = 0; q < 3; q++) N[r][q] = D[r][0] * R[0][q] + D[r][1] * R[1][q] + D[r][2] * R[2][q];
            for (int r = 0; r < 3; r++) for (int q = 0; q < 3; q++) R[r][q] = N[r][q];
        }
        double *o = out + 6 * j;
        o[0] = t[0]; o[1] = t[1]; o[2] = t[2];
        o[3] = atan2(R[1][0], R[0][0]);
        o[4] = atan2(-R[2][0], hypot(R[0][0], R[1][0]));
        o[5] = atan2(R[2][1], R[2][2]);
        iters[j] = it;
    }
    return (now_ns() - t0) / n;
}

double ik_loop(int n, const double *x, const double *b, const double *p, double *L) {
    double t0 = now_ns();
    for (int j = 0; j < n; j++) {
        const double *q = x + 6 * j;
        double R[3][3];
        rotation(q[3], q[4], q[5], R);
        for (int i = 0; i < 6; i++) {
            double d[3];
            for (int k = 0; k < 3; k++)
                d[k] = q[k] + R[k][0] * p[3 * i] + R[k][1] * p[3 * i + 1] + R[k][2] * p[3 * i + 2] - b[3 * i + k];
            L[6 * j + i] = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
        }
    }
    return (now_ns() - t0) / n;
}
