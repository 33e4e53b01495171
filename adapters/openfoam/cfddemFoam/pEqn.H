// Pressure corrector for the volume-averaged continuity  d(eps)/dt + div(phi) = 0,
// phi = (eps U)_f & Sf: with U = HbyA + rAU (bodyForce - grad(p_rgh)),
//     laplacian((eps rAU)_f, p_rgh) = div((eps HbyA)_f & Sf + (eps rAU)_f bodyForce_f & Sf) + d(eps)/dt.
// At eps = 1 every term reduces to pimpleFoam's.
const clockTime pressureClock;

volScalarField rAU(1.0/UEqn.A());
surfaceScalarField rAUepsf("rAUepsf", fvc::interpolate(eps*rAU));
volVectorField HbyA(constrainHbyA(rAU*UEqn.H(), U, p_rgh));

// The body forces' face flux with the pressure gradient's weight (eps rAU)_f, so that where they
// balance -grad(p_rgh) on a face they do so exactly, whatever their jump between the cells
surfaceScalarField phiForces
(
    "phiForces",
    rAUepsf*(fvc::interpolate(bodyForce) & mesh.Sf())
);

// eps plays the part rho plays in the compressible ddtCorr (the Rhie-Chow time-derivative
// correction), which compares phi.oldTime() with the interpolated eps.oldTime()*U.oldTime(); the
// predicted flux interpolates eps*HbyA the same way, else the correction works against a
// difference interpolate(eps U) - interpolate(eps) interpolate(U) that is not an error of phi and
// the cell velocities drift from the face fluxes as dt shrinks (checked with a moving eps blob).
surfaceScalarField phiHbyA
(
    "phiHbyA",
    fvc::flux(eps*HbyA)
  + rAUepsf*fvc::ddtCorr(eps, U, phi)
);

if (p_rgh.needReference())
{
    adjustPhi(phiHbyA, U, p_rgh);
}

// After adjustPhi, which would take the forces' flux through the walls for a specified inflow;
// constrainPressure balances it with the walls' pressure gradient
phiHbyA += phiForces;

if (pimple.nCorrPISO() <= 1)
{
    tUEqn.clear();
}

// Zero flux through the walls and the inlet's own flux whatever the body forces: fixedFluxPressure
// gets its gradient here from the phiHbyA that holds them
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

        p_rgh.relax();

        // The cell velocity from the face balance of forces and pressure, as buoyantPimpleFoam
        U = HbyA + rAU*fvc::reconstruct((phiForces - pEqn.flux())/rAUepsf);
        U.correctBoundaryConditions();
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

pressureSeconds += pressureClock.elapsedTime();
