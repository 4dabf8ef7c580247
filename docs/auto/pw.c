#include "auto_f2c.h"
#include <math.h>
/* Paper eq. (3): u = (x, X, Y, Z), par = (r, sigma, A, B) */
int func (integer ndim, const doublereal *u, const integer *icp, const doublereal *par,
          integer ijac, doublereal *f, doublereal *dfdu, doublereal *dfdp)
{
  doublereal r = par[0], s = par[1], A = par[2], B = par[3];
  f[0] = u[1];
  f[1] = s * (u[2] - u[1] + A * sin(B * u[0]));
  f[2] = -u[1] * u[3] + r * u[1] - u[2];
  f[3] = u[1] * u[2] - u[3];
  return 0;
}
int stpnt (integer ndim, doublereal t, doublereal *u, doublereal *par)
{
  par[0] = 4.0; par[1] = 8.0; par[2] = 1.0; par[3] = 5.0;
  u[0] = 3.14159265358979323846 / 5.0; u[1] = 0.0; u[2] = 0.0; u[3] = 0.0;
  return 0;
}
int bcnd (integer ndim, const doublereal *par, const integer *icp, integer nbc,
          const doublereal *u0, const doublereal *u1, integer ijac, doublereal *fb, doublereal *dbc) { return 0; }
int icnd (integer ndim, const doublereal *par, const integer *icp, integer nint,
          const doublereal *u, const doublereal *uold, const doublereal *udot,
          const doublereal *upold, integer ijac, doublereal *fi, doublereal *dint) { return 0; }
int fopt (integer ndim, const doublereal *u, const integer *icp, const doublereal *par,
          integer ijac, doublereal *fs, doublereal *dfdu, doublereal *dfdp) { return 0; }
int pvls (integer ndim, const doublereal *u, doublereal *par) { return 0; }
