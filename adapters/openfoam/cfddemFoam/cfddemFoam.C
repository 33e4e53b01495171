/*---------------------------------------------------------------------------*\
Application
    cfddemFoam

Description
    Transient solver for the liquid of a CFD-DEM run driven by cfddem: the volume-averaged
    incompressible Navier-Stokes equations with constant rho (adapters/openfoam/README.md,
    "Equations, as coded"; F, K and Us as in docs/coupling.md, "Exchange"),

        d(eps)/dt + div(eps U) = 0
        rho [d(eps U)/dt + div(eps U U)] = -grad(p) + div(tau) + F + K (Us - U) + eps rho g

    solved with PIMPLE for p_rgh = p/rho - g.h. eps, F, K and Us come from cfddem at every exchange;
    cfddemFoam advances by exactly the dt it is given (sub-stepping at maxCo) and replies U, grad(p),
    div(tau) and p in SI units, p with its hydrostatic part.

    -standalone runs it as an ordinary single-phase solver (eps = 1, no exchange, deltaT and
    endTime from controlDict), to check the solver itself against known flows and pimpleFoam.

\*---------------------------------------------------------------------------*/

#include "fvCFD.H"
#include "pimpleControl.H"
#include "uniformDimensionedFields.H"
#include "fixedFluxPressureFvPatchScalarField.H"
#include "zeroGradientFvPatchFields.H"
#include "clockTime.H"
#include "cfddemCoupling.H"

// * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * //

int main(int argc, char *argv[])
{
    argList::addNote
    (
        "Volume-averaged incompressible PIMPLE solver for the liquid of a"
        " cfddem CFD-DEM run."
    );
    argList::addBoolOption
    (
        "standalone",
        "Run without cfddem: eps = 1, no exchange, deltaT and endTime"
        " from controlDict"
    );

    #include "setRootCase.H"
    #include "createTime.H"
    #include "createMesh.H"

    pimpleControl pimple(mesh);

    #include "createFields.H"
    #include "initContinuityErrs.H"

    // Courant number of the interstitial velocity (phi over eps) for a time step deltaT
    auto courantNo = [&](const scalar deltaT)
    {
        const scalarField sumPhi
        (
            fvc::surfaceSum(mag(phi))().primitiveField()
           /max(eps.primitiveField(), SMALL)
        );
        return 0.5*gMax(sumPhi/mesh.V().field())*deltaT;
    };

    // Accumulated by pEqn.H
    scalar pressureSeconds = 0;
    scalar globalContErr = 0;

    if (args.found("standalone"))
    {
        #include "standaloneLoop.H"

        Info<< "End\n" << endl;
        return 0;
    }

    // ---- Coupled with cfddem: per exchange, receive eps and the exchange fields, advance by the
    // step's dt, reply the fields cfddem takes the fluid-particle forces from

    cfddemCoupling coupling(mesh);
    runTime.setEndTime(coupling.info().end_time);

    // Sub-steps keep the Courant number below maxCo (controlDict, default 0.5)
    const scalar maxCo = runTime.controlDict().lookupOrDefault<scalar>("maxCo", 0.5);

    label fluidSteps = 0;
    scalarField epsStart(eps.primitiveField());
    scalarField epsEnd(eps.primitiveField());

    Info<< "\nStarting the exchange loop\n" << endl;

    while (true)
    {
        const CfddemStepIn& in = coupling.receive();

        if (in.command == CFDDEM_CMD_STOP)
        {
            Info<< "cfddem: stop at step " << in.step << ", time " << runTime.value() << endl;
            runTime.writeNow();
            break;
        }

        const clockTime stepClock;
        pressureSeconds = 0;
        scalar stepContErr = 0;
        scalar stepMaxCo = 0;

        // cfddem's clock is the reference: adopt its time if ours differs (a restart)
        if (mag(runTime.value() - in.time) > 1e-12*max(mag(in.time), 1.0))
        {
            runTime.setTime(in.time, runTime.timeIndex());
        }

        if (in.command == CFDDEM_CMD_INIT)
        {
            // The initial eps for both time levels; no advance
            coupling.copyVoidFraction(epsEnd);
            eps.primitiveFieldRef() = epsEnd;
            eps.correctBoundaryConditions();
            eps.oldTime().primitiveFieldRef() = epsEnd;
            eps.oldTime().correctBoundaryConditions();
            phi = fvc::flux(eps*U);
            p = p0 + rho*(p_rgh + ghp);
        }
        else
        {
            #include "subSteps.H"
        }

        // The fields cfddem takes the fluid-particle forces from, computed on this mesh
        // grad(p) with the imposed mean gradient, which the periodic p does not hold: what the
        // particles feel, as on the built-in solver
        const volVectorField gradp(fvc::grad(p) + meanPressureGradient);
        const volVectorField divTau
        (
            rho*(fvc::laplacian(nu, U) + fvc::div(nu*dev2(T(fvc::grad(U)))))
        );

        CfddemStepReport report;
        report.time = runTime.value();
        report.solve_seconds = stepClock.elapsedTime();
        report.pressure_seconds = pressureSeconds;
        report.fluid_steps = fluidSteps;
        report.max_courant = stepMaxCo;
        report.continuity_error = stepContErr;

        coupling.reply(U, gradp, divTau, p, report);

        runTime.printExecutionTime(Info);
    }

    Info<< "End\n" << endl;

    return 0;
}


// ************************************************************************* //
