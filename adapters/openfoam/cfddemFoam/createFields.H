// The liquid: constant density and viscosity (kinematic formulation, like pimpleFoam)
Info<< "Reading transportProperties\n" << endl;

IOdictionary transportProperties
(
    IOobject
    (
        "transportProperties",
        runTime.constant(),
        mesh,
        IOobject::MUST_READ_IF_MODIFIED,
        IOobject::NO_WRITE
    )
);

// rho converts between the kinematic equations solved here and the SI fields cfddem exchanges
const dimensionedScalar rho("rho", dimDensity, transportProperties);
const dimensionedScalar nu("nu", dimViscosity, transportProperties);

// Pressure at the top of the liquid (where g.h = 0), Pa; the reported p includes it
const dimensionedScalar p0
(
    "p0",
    dimPressure,
    transportProperties.lookupOrDefault<scalar>("p0", 0)
);

#include "readGravitationalAcceleration.H"
#include "readhRef.H"
#include "gh.H"

// G, Pa/m: the mean pressure gradient cfddem imposes along periodic axes (0 on the others), the
// pressure being p' + G.x with p' periodic (docs/case-file.md, [fluid] mean_pressure_gradient)
const dimensionedVector meanPressureGradient("meanPressureGradient", dimPressure/dimLength,
    transportProperties.lookupOrDefault<vector>("meanPressureGradient", Zero));

// Gravity along the periodic axes, where a periodic pressure holds no hydrostatic part
const dimensionedVector gPeriodic("gPeriodic", dimAcceleration,
    transportProperties.lookupOrDefault<vector>("periodicGravity", Zero));

// UEqn.H's uniform drive per unit mass. -G/rho is not weighted by eps because the built-in solver
// adds -G, unweighted, to its momentum per unit volume (d(eps rho u)/dt), so both back-ends drive
// the same flow; +gPeriodic because -(1 - eps) g counts the liquid's own weight as carried by a
// hydrostatic gradient, which the periodic p_rgh does not hold along a periodic axis.
const dimensionedVector meanDrive("meanDrive", gPeriodic - meanPressureGradient/rho);

// g.h of the reported p: gh without the periodic axes (still 0 at the top, where gravity points
// away from), so that p is periodic where p_rgh is and its gradient is right across cyclic faces
vector ghpTop(mesh.bounds().max());
for (direction d = 0; d < vector::nComponents; ++d)
{
    if (g.value()[d] > 0) ghpTop[d] = mesh.bounds().min()[d];
}
const volScalarField ghp
(
    "ghp",
    gh - (gPeriodic & (mesh.C() - dimensionedVector("ghpTop", dimLength, ghpTop)))
);

Info<< "Reading field p_rgh\n" << endl;
// p_rgh = p/rho - g.h (kinematic): at rest in a closed box it is uniform, so the hydrostatic state
// is exact whatever the mesh, and the walls take fixedFluxPressure
volScalarField p_rgh
(
    IOobject
    (
        "p_rgh",
        runTime.timeName(),
        mesh,
        IOobject::MUST_READ,
        IOobject::AUTO_WRITE
    ),
    mesh
);

Info<< "Reading field U\n" << endl;
volVectorField U
(
    IOobject
    (
        "U",
        runTime.timeName(),
        mesh,
        IOobject::MUST_READ,
        IOobject::AUTO_WRITE
    ),
    mesh
);

// The pressure in Pa including the hydrostatic part (p' of a periodic axis): what cfddem takes
// buoyancy from
Info<< "Calculating field p\n" << endl;
volScalarField p
(
    IOobject
    (
        "p",
        runTime.timeName(),
        mesh,
        IOobject::NO_READ,
        IOobject::AUTO_WRITE
    ),
    p0 + rho*(p_rgh + ghp)
);

// Fluid volume fraction; 1 unless a file says otherwise, replaced by cfddem's at every step
Info<< "Reading field epsilon\n" << endl;
volScalarField eps
(
    IOobject
    (
        "epsilon",
        runTime.timeName(),
        mesh,
        IOobject::READ_IF_PRESENT,
        IOobject::AUTO_WRITE
    ),
    mesh,
    dimensionedScalar("one", dimless, 1.0),
    zeroGradientFvPatchScalarField::typeName
);
// Keep the previous time level: d(eps)/dt enters the pressure equation
eps.oldTime();

// The superficial volumetric flux: phi = (eps U)_f & Sf, so that d(eps)/dt + div(phi) = 0
Info<< "Reading/calculating face flux field phi\n" << endl;
surfaceScalarField phi
(
    IOobject
    (
        "phi",
        runTime.timeName(),
        mesh,
        IOobject::READ_IF_PRESENT,
        IOobject::AUTO_WRITE
    ),
    fvc::flux(eps*U)
);

label pRefCell = 0;
scalar pRefValue = 0.0;
setRefCell(p_rgh, pimple.dict(), pRefCell, pRefValue);
mesh.setFluxRequired(p_rgh.name());

// The exchange with the particles, per unit mass of liquid (cfddem sends them per unit volume):
// the explicit source F/rho, the implicit coefficient K/rho and the particles' mean velocity
volVectorField fExch
(
    IOobject("fExch", runTime.timeName(), mesh),
    mesh,
    dimensionedVector("zero", dimAcceleration, Zero)
);

volScalarField KExch
(
    IOobject("KExch", runTime.timeName(), mesh),
    mesh,
    dimensionedScalar("zero", inv(dimTime), 0.0)
);

volVectorField Us
(
    IOobject("Us", runTime.timeName(), mesh),
    mesh,
    dimensionedVector("zero", dimVelocity, Zero)
);

// d(eps)/dt of the current time step
volScalarField dEpsdt
(
    IOobject("ddt(epsilon)", runTime.timeName(), mesh),
    mesh,
    dimensionedScalar("zero", inv(dimTime), 0.0)
);

// The explicit forces per unit mass of liquid, F/rho + K/rho Us - (1 - eps) g (set in UEqn.H): one
// field, so that any further uniform or body force is added to it and enters the face flux with it.
// zeroGradient: a boundary face (the outlet's) sees its cell's force.
volVectorField bodyForce
(
    IOobject("bodyForce", runTime.timeName(), mesh),
    mesh,
    dimensionedVector("zero", dimAcceleration, Zero),
    zeroGradientFvPatchVectorField::typeName
);
