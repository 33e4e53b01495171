// The standalone run: an ordinary single-phase solver at eps = 1, with no exchange and deltaT and
// endTime from controlDict, to check the solver against known flows and pimpleFoam.

Info<< "\nStandalone: eps = 1, no exchange\n" << endl;
if (gMax(mag(eps.primitiveField() - 1.0)) > 0)
{
    WarningInFunction
        << "-standalone runs at eps = 1: the epsilon of "
        << runTime.timeName() << " is ignored" << endl;

    // phi was made with that epsilon: the flux at eps = 1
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
