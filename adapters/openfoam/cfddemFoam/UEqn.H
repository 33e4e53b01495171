// Volume-averaged momentum, divided by the constant rho:
//     d(eps U)/dt + div(phi U) = -grad(p)/rho + div(tau)/rho + F/rho + K/rho (Us - U) + eps g
// with tau = rho nu (grad(U) + grad(U)^T - 2/3 div(U) I), the built-in solver's stress with no
// bulk viscosity (pimpleFoam's laminar form, so that both agree at eps = 1).
// F already holds the reaction of the particles' pressure-gradient and viscous forces, so the full
// -grad(p) stays here. With p = p0 + rho (p_rgh + g.h), -grad(p)/rho + eps g = -grad(p_rgh) - (1 - eps) g.
//
// The explicit forces, bodyForce = F/rho + K/rho Us - (1 - eps) g, are balanced on the faces like
// -grad(p_rgh) (Mencinger & Zun 2007, buoyantPimpleFoam's phig): in the cell source they would
// jump where eps and the drag do, at a bed's top, and drive a layer-to-layer pressure oscillation.
bodyForce = fExch + KExch*Us - (1.0 - eps)*g + meanDrive;  // meanDrive: a periodic liquid's drive
bodyForce.correctBoundaryConditions();

// The implicit drag stays in the matrix: it only enlarges A, and 1/A weights the pressure
// gradient and the body forces on the faces alike, so it cannot unbalance them.
tmp<fvVectorMatrix> tUEqn
(
    fvm::ddt(eps, U) + fvm::div(phi, U)
  - fvm::laplacian(nu, U)
  - fvc::div(nu*dev2(T(fvc::grad(U))))
  + fvm::Sp(KExch, U)
);
fvVectorMatrix& UEqn = tUEqn.ref();

UEqn.relax();

if (pimple.momentumPredictor())
{
    // The forces reconstructed from the same face values the pressure corrector balances
    solve
    (
        UEqn
     ==
        fvc::reconstruct
        (
            (fvc::interpolate(bodyForce) & mesh.Sf())
          - fvc::snGrad(p_rgh)*mesh.magSf()
        )
    );
}
