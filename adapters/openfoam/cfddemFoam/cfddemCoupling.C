#include "cfddemCoupling.H"
#include "Pstream.H"
#include "OSspecific.H"

#include <cmath>
#include <cstdlib>
#include <string>

// * * * * * * * * * * * * * * * Private Functions * * * * * * * * * * * * * //

void Foam::cfddemCoupling::release() const
{
    // FatalError exits without running destructors: close the channels first, so cfddem sees
    // the peer go at once and no shared memory is left behind
    cfddem_bridge_close(bridge_);
    bridge_ = nullptr;
}


void Foam::cfddemCoupling::check(const int32_t rc, const char* call)
{
    if (rc == CFDDEM_OK)
    {
        return;
    }

    // Copy the message before closing: close may reset the thread's last error
    const std::string message(cfddem_bridge_last_error());
    release();

    FatalErrorInFunction
        << "cfddem bridge: " << call << " failed (code " << rc << "): "
        << message.c_str() << nl
        << "    (rank " << Pstream::myProcNo() << " of " << Pstream::nProcs()
        << ", run " << getEnv("CFDDEM_RUN_ID") << ')'
        << exit(FatalError);
}


const double* Foam::cfddemCoupling::field
(
    const double* data,
    const char* name
) const
{
    if (!data)
    {
        release();
        FatalErrorInFunction
            << "cfddem bridge: step " << in_.step << " (command "
            << in_.command << ") has no " << name << " field"
            << exit(FatalError);
    }
    return data;
}


// * * * * * * * * * * * * * * * * Constructors  * * * * * * * * * * * * * * //

Foam::cfddemCoupling::cfddemCoupling(const fvMesh& mesh)
:
    mesh_(mesh),
    bridge_(nullptr),
    info_(),
    in_(),
    stepOpen_(false)
{
    const std::string runId(getEnv("CFDDEM_RUN_ID"));
    if (runId.empty())
    {
        FatalErrorInFunction
            << "cfddem bridge: CFDDEM_RUN_ID is not set: cfddemFoam is started by"
            << " cfddem (cfddem run CASE --fluid openfoam), or run it with -standalone"
            << exit(FatalError);
    }

    // cfddem passes its timeout; 5 s is the bridge's default
    double timeout = 5.0;
    const std::string timeoutText(getEnv("CFDDEM_TIMEOUT"));
    if (!timeoutText.empty())
    {
        char* end = nullptr;
        timeout = std::strtod(timeoutText.c_str(), &end);
        if (end == timeoutText.c_str() || *end != '\0' || !(timeout > 0))
        {
            FatalErrorInFunction
                << "cfddem bridge: CFDDEM_TIMEOUT = '" << timeoutText.c_str()
                << "' is not a positive number of seconds"
                << exit(FatalError);
        }
    }

    bridge_ = cfddem_bridge_open
    (
        runId.c_str(),
        Pstream::myProcNo(),
        Pstream::nProcs(),
        timeout
    );
    if (!bridge_)
    {
        check(CFDDEM_E_IPC, "cfddem_bridge_open");
    }

    // The rank's own cells in OpenFOAM's local order: centre, volume, and the axis-aligned
    // bounds of the cell's points (cfddem maps its mesh to these)
    const label nCells = mesh_.nCells();
    const pointField& points = mesh_.points();
    const labelListList& cellPoints = mesh_.cellPoints();

    List<double> bounds(6*nCells);
    forAll(cellPoints, celli)
    {
        boundBox bb(points, cellPoints[celli], false);
        for (direction d = 0; d < 3; ++d)
        {
            bounds[6*celli + d] = bb.min()[d];
            bounds[6*celli + 3 + d] = bb.max()[d];
        }
    }

    // vectorField is x,y,z interleaved, the header's layout
    check
    (
        cfddem_bridge_handshake
        (
            bridge_,
            nCells,
            reinterpret_cast<const double*>(mesh_.C().primitiveField().cdata()),
            mesh_.V().field().cdata(),
            bounds.cdata(),
            &info_
        ),
        "cfddem_bridge_handshake"
    );

    Info<< "cfddem: connected (run " << runId.c_str() << ", " << Pstream::nProcs()
        << " rank(s), timeout " << timeout << " s): end time " << info_.end_time
        << " s, coupling dt " << info_.coupling_dt << " s, "
        << (semiImplicit() ? "semi-implicit" : "explicit") << " exchange" << endl;
}


// * * * * * * * * * * * * * * * * Destructor  * * * * * * * * * * * * * * * //

Foam::cfddemCoupling::~cfddemCoupling()
{
    cfddem_bridge_close(bridge_);
}


// * * * * * * * * * * * * * * * Member Functions  * * * * * * * * * * * * * //

const CfddemStepIn& Foam::cfddemCoupling::receive()
{
    check(cfddem_bridge_receive_step(bridge_, &in_), "cfddem_bridge_receive_step");

    if (in_.n_cells != mesh_.nCells())
    {
        release();
        FatalErrorInFunction
            << "cfddem bridge: step " << in_.step << " carries " << in_.n_cells
            << " cells, this rank has " << mesh_.nCells()
            << exit(FatalError);
    }
    if
    (
        in_.command != CFDDEM_CMD_INIT
     && in_.command != CFDDEM_CMD_ADVANCE
     && in_.command != CFDDEM_CMD_STOP
    )
    {
        release();
        FatalErrorInFunction
            << "cfddem bridge: step " << in_.step << " has unknown command "
            << in_.command << exit(FatalError);
    }
    if (in_.command == CFDDEM_CMD_ADVANCE && !(in_.dt > 0))
    {
        release();
        FatalErrorInFunction
            << "cfddem bridge: step " << in_.step << " asks to advance by dt = "
            << in_.dt << " s" << exit(FatalError);
    }

    stepOpen_ = (in_.command != CFDDEM_CMD_STOP);
    return in_;
}


void Foam::cfddemCoupling::copyVoidFraction(scalarField& eps) const
{
    const double* src = field(in_.void_fraction, "void_fraction");
    forAll(eps, celli)
    {
        // d(eps U)/dt degenerates at eps = 0; cfddem bounds eps from below (min_void_fraction)
        const scalar e = src[celli];
        if (!(e > 0 && e <= 1 + 1e-9))
        {
            release();   // src is cfddem's memory: not read after this
            FatalErrorInFunction
                << "cfddem bridge: step " << in_.step << " gives void fraction "
                << e << " in cell " << celli << " at "
                << mesh_.C()[celli] << "; it must be in (0, 1]"
                << exit(FatalError);
        }
        eps[celli] = e;
    }
}


void Foam::cfddemCoupling::copyExchange
(
    const dimensionedScalar& rho,
    volVectorField& fExch,
    volScalarField& KExch,
    volVectorField& Us
) const
{
    const scalar rRho = 1.0/rho.value();

    const double* f = field(in_.force_density, "force_density");
    vectorField& fI = fExch.primitiveFieldRef();
    forAll(fI, celli)
    {
        fI[celli] = rRho*vector(f[3*celli], f[3*celli + 1], f[3*celli + 2]);
    }

    scalarField& KI = KExch.primitiveFieldRef();
    vectorField& UsI = Us.primitiveFieldRef();
    if (semiImplicit())
    {
        const double* K = field(in_.implicit_coefficient, "implicit_coefficient");
        const double* v = field(in_.particle_velocity, "particle_velocity");
        forAll(KI, celli)
        {
            KI[celli] = rRho*K[celli];
            UsI[celli] = vector(v[3*celli], v[3*celli + 1], v[3*celli + 2]);
        }
    }
    else
    {
        KI = 0;
        UsI = Zero;
    }

    // A non-finite source would only surface as a failed linear solve: name it here
    forAll(fI, celli)
    {
        if (!std::isfinite(mag(fI[celli])) || !std::isfinite(KI[celli]) || KI[celli] < 0
         || !std::isfinite(mag(UsI[celli])))
        {
            release();
            FatalErrorInFunction
                << "cfddem bridge: step " << in_.step << " gives a non-finite (or"
                << " negative K) exchange in cell " << celli << " at "
                << mesh_.C()[celli] << ": F/rho " << fI[celli] << ", K/rho "
                << KI[celli] << ", particle velocity " << UsI[celli]
                << exit(FatalError);
        }
    }

    fExch.correctBoundaryConditions();
    KExch.correctBoundaryConditions();
    Us.correctBoundaryConditions();
}


void Foam::cfddemCoupling::reply
(
    const volVectorField& U,
    const volVectorField& gradp,
    const volVectorField& divTau,
    const volScalarField& p,
    const CfddemStepReport& report
)
{
    if (!stepOpen_)
    {
        release();
        FatalErrorInFunction
            << "cfddem bridge: reply without a step to answer" << exit(FatalError);
    }

    CfddemStepOut out;
    check(cfddem_bridge_loan_reply(bridge_, &out), "cfddem_bridge_loan_reply");

    if (out.n_cells != mesh_.nCells())
    {
        release();
        FatalErrorInFunction
            << "cfddem bridge: the loaned reply holds " << out.n_cells
            << " cells, this rank has " << mesh_.nCells() << exit(FatalError);
    }

    // Straight into shared memory, cell by cell in the rank's order
    const vectorField& UI = U.primitiveField();
    const vectorField& gradpI = gradp.primitiveField();
    const vectorField& divTauI = divTau.primitiveField();
    const scalarField& pI = p.primitiveField();
    forAll(UI, celli)
    {
        for (direction d = 0; d < 3; ++d)
        {
            out.velocity[3*celli + d] = UI[celli][d];
            out.pressure_gradient[3*celli + d] = gradpI[celli][d];
            out.viscous_stress_divergence[3*celli + d] = divTauI[celli][d];
        }
        out.pressure[celli] = pI[celli];
    }

    check(cfddem_bridge_send_reply(bridge_, &report), "cfddem_bridge_send_reply");
    stepOpen_ = false;
}

// ************************************************************************* //
