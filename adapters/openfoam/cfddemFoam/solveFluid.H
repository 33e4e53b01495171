// One time step (runTime already advanced, eps and eps.oldTime() set): the PIMPLE loop.

// d(eps)/dt from the two time levels (Euler, as the time scheme must be). A closed box holds a
// fixed volume of liquid, so the pressure equation is only solvable if d(eps)/dt sums to zero;
// the particles' volume is conserved by cfddem only to round-off, so remove the remainder.
dEpsdt = fvc::ddt(eps);
if (p_rgh.needReference())
{
    dEpsdt -= dEpsdt.weightedAverage(mesh.V());
}

while (pimple.loop())
{
    #include "UEqn.H"

    // --- Pressure corrector loop
    while (pimple.correct())
    {
        #include "pEqn.H"
    }
}

// The pressure in Pa with its hydrostatic part, as cfddem expects it
p = p0 + rho*(p_rgh + ghp);
