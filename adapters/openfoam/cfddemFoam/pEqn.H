// Pressure corrector for the volume-averaged continuity  d(eps)/dt + div(phi) = 0,
// phi = eps_f (U_f & Sf): with U = HbyA - rAU grad(p_rgh),
//     laplacian(eps_f rAU_f, p_rgh) = div(eps_f (HbyA_f & Sf)) + d(eps)/dt.
// At eps = 1 every term reduces to pimpleFoam's.
const clockTime pressureClock;

volScalarField rAU(1.0/UEqn.A());
surfaceScalarField rAUepsf("rAUepsf", fvc::interpolate(eps*rAU));
volVectorField HbyA(constrainHbyA(rAU*UEqn.H(), U, p_rgh));

// eps plays the part rho plays in the compressible ddtCorr (Rhie-Chow time-derivative correction)
surfaceScalarField phiHbyA
(
    "phiHbyA",
    fvc::interpolate(eps)*fvc::flux(HbyA)
  + rAUepsf*fvc::ddtCorr(eps, U, phi)
);

if (p_rgh.needReference())
{
    adjustPhi(phiHbyA, U, p_rgh);
}

if (pimple.nCorrPISO() <= 1)
{
    tUEqn.clear();
}

// Zero flux through the walls whatever the body forces: fixedFluxPressure gets its gradient here
constrainPressure(p_rgh, eps, U, phiHbyA, rAUepsf);

while (pimple.correctNonOrthogonal())
{
    fvScalarMatrix pEqn
    (
        fvm::laplacian(rAUepsf, p_rgh) == fvc::div(phiHbyA) + dEpsdt
    );

    pEqn.setReference(pRefCell, pRefValue);

    pEqn.solve(mesh.solver(p_rgh.select(pimple.finalInnerIter())));

    if (pimple.finalNonOrthogonalIter())
    {
        phi = phiHbyA - pEqn.flux();
    }
}

// Continuity errors of the volume-averaged equation (continuityErrs.H with d(eps)/dt)
{
    volScalarField contErr(dEpsdt + fvc::div(phi));

    const scalar sumLocalContErr =
        runTime.deltaTValue()*mag(contErr)().weightedAverage(mesh.V()).value();

    globalContErr =
        runTime.deltaTValue()*contErr.weightedAverage(mesh.V()).value();
    cumulativeContErr += globalContErr;

    Info<< "time step continuity errors : sum local = " << sumLocalContErr
        << ", global = " << globalContErr
        << ", cumulative = " << cumulativeContErr
        << endl;
}

p_rgh.relax();

U = HbyA - rAU*fvc::grad(p_rgh);
U.correctBoundaryConditions();

pressureSeconds += pressureClock.elapsedTime();
