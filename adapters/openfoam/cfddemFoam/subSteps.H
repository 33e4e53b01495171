// One ADVANCE of the coupled run: from the current time to tEnd = time + in.dt, in sub-steps.
// Before each sub-step, the rest of the step is split into the fewest equal parts that keep the
// Courant number of the current flow below maxCo, so a flow that speeds up within the step gets
// smaller sub-steps; the last one ends on tEnd.

coupling.copyExchange(rho, fExch, KExch, Us);

// eps is given at the END of the step: blend it linearly over the sub-steps, so d(eps)/dt is the
// same (eps_end - eps_start)/dt in each of them
epsStart = eps.primitiveField();
coupling.copyVoidFraction(epsEnd);

const scalar tStart = runTime.value();
const scalar tEnd = tStart + in.dt;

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
