/*---------------------------------------------------------------------------*\
Application
    cfddemFoam

Description
    Transient solver for the liquid of a CFD-DEM run driven by cfddem: the volume-averaged
    incompressible Navier-Stokes equations (physics.md eqs. 1-2 with constant rho),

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

    const bool standalone = args.found("standalone");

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

    if (standalone)
    {
        Info<< "\nStandalone: eps = 1, no exchange\n" << endl;
        if (gMax(mag(eps.primitiveField() - 1.0)) > 0)
        {
            WarningInFunction
                << "-standalone runs at eps = 1: the epsilon of "
                << runTime.timeName() << " is ignored" << endl;
            eps == dimensionedScalar("one", dimless, 1.0);
            phi = fvc::flux(U);
        }
        eps == dimensionedScalar("one", dimless, 1.0);
        eps.oldTime() == dimensionedScalar("one", dimless, 1.0);

        Info<< "\nStarting time loop\n" << endl;

        while (runTime.run())
        {
            const scalar CoNum = courantNo(runTime.deltaTValue());

            ++runTime;

            Info<< "Time = " << runTime.timeName() << nl
                << "Courant Number max: " << CoNum << nl << endl;

            // eps stays 1: keep the old level equal to it
            eps.oldTime() == eps;

            #include "solveFluid.H"

            runTime.write();

            runTime.printExecutionTime(Info);
        }

        Info<< "End\n" << endl;
        return 0;
    }

    // ---- Coupled with cfddem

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
            p = p0 + rho*(p_rgh + gh);
        }
        else
        {
            coupling.copyExchange(rho, fExch, KExch, Us);

            // eps is given at the END of the step: blend it linearly over the sub-steps, so
            // d(eps)/dt is the same (eps_end - eps_start)/dt in each of them
            epsStart = eps.primitiveField();
            coupling.copyVoidFraction(epsEnd);

            const scalar tStart = runTime.value();
            const scalar tEnd = tStart + in.dt;

            // Sub-steps: before each, the rest of the step is split into the fewest equal parts
            // that keep the Courant number of the current flow below maxCo, so a flow that
            // speeds up within the step gets smaller sub-steps; the last one ends on tEnd.
            scalar wOld = 0;     // fraction of the step done
            label sub = 0;
            bool last = false;
            while (!last)
            {
                const scalar remaining = tEnd - runTime.value();
                const label nLeft =
                    max(label(1), label(std::ceil(courantNo(remaining)/maxCo - 1e-9)));
                last = (nLeft == 1);
                const scalar deltaT = last ? remaining : remaining/nLeft;
                runTime.setDeltaT(deltaT, false);

                ++runTime;
                ++fluidSteps;
                ++sub;

                const scalar w = last ? 1 : (runTime.value() - tStart)/in.dt;
                eps.primitiveFieldRef() = (1 - w)*epsStart + w*epsEnd;
                eps.correctBoundaryConditions();
                eps.oldTime().primitiveFieldRef() = (1 - wOld)*epsStart + wOld*epsEnd;
                eps.oldTime().correctBoundaryConditions();
                wOld = w;

                const scalar CoNum = courantNo(deltaT);
                stepMaxCo = max(stepMaxCo, CoNum);

                Info<< "Time = " << runTime.timeName() << " (step " << in.step
                    << ", sub-step " << sub << ", " << nLeft - 1 << " more planned)" << nl
                    << "Courant Number max: " << CoNum << nl << endl;

                #include "solveFluid.H"

                // The flow may have sped up within the sub-step: report the larger
                stepMaxCo = max(stepMaxCo, courantNo(deltaT));
                stepContErr += globalContErr;

                runTime.write();
            }

            // Exactly where cfddem expects the fluid (the sum of the sub-steps is tEnd to round-off)
            runTime.setTime(tEnd, runTime.timeIndex());
        }

        // The fields cfddem takes the fluid-particle forces from, computed on this mesh
        const volVectorField gradp(fvc::grad(p));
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
