// Volume-averaged momentum, divided by the constant rho:
//     d(eps U)/dt + div(phi U) = -grad(p)/rho + div(tau)/rho + F/rho + K/rho (Us - U) + eps g
// with tau = rho nu (grad(U) + grad(U)^T - 2/3 div(U) I), the built-in solver's stress with no
// bulk viscosity (pimpleFoam's laminar form, so that both agree at eps = 1).
// F already holds the reaction of the particles' pressure-gradient and viscous forces, so the full
// -grad(p) stays here. With p = p0 + rho (p_rgh + g.h), -grad(p)/rho + eps g = -grad(p_rgh) - (1 - eps) g.

tmp<fvVectorMatrix> tUEqn
(
    fvm::ddt(eps, U) + fvm::div(phi, U)
  - fvm::laplacian(nu, U)
  - fvc::div(nu*dev2(T(fvc::grad(U))))
  + fvm::Sp(KExch, U)
 ==
    fExch + KExch*Us - (1.0 - eps)*g
  + meanDrive  // the imposed mean pressure gradient of a periodic liquid (createFields.H)
);
fvVectorMatrix& UEqn = tUEqn.ref();

UEqn.relax();

if (pimple.momentumPredictor())
{
    solve(UEqn == -fvc::grad(p_rgh));
}
