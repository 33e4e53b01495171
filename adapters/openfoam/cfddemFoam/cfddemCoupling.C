#include "cfddemCoupling.H"
#include "Pstream.H"
#include "OSspecific.H"

#include <cmath>
#include <string>

// * * * * * * * * * * * * * * * Private Functions * * * * * * * * * * * * * //

Foam::Ostream& Foam::cfddemCoupling::fail() const
{
    // FatalError exits without running destructors: close the channels first, so cfddem sees
    // the peer go at once and no shared memory is left behind
    cfddem_bridge_close(bridge_);
    bridge_ = nullptr;

    return FatalErrorInFunction << "cfddem bridge: ";
}


void Foam::cfddemCoupling::check(const int32_t rc, const char* call) const
{
    if (rc != CFDDEM_OK)
    {
        // Copied before fail() closes the channels: closing may reset the thread's last error
        const std::string message(cfddem_bridge_last_error());

        fail()
            << call << " failed (code " << rc << "): " << message.c_str() << nl
            << "    (rank " << Pstream::myProcNo() << " of " << Pstream::nProcs()
            << ", run " << getEnv("CFDDEM_RUN_ID") << ')'
            << exit(FatalError);
    }
}


// * * * * * * * * * * * * * * * * Constructors  * * * * * * * * * * * * * * //

Foam::cfddemCoupling::cfddemCoupling(const fvMesh& mesh)
:
    mesh_(mesh),
    bridge_(nullptr),
    info_(),
    in_()
{
    // The run id from CFDDEM_RUN_ID and the timeout from CFDDEM_TIMEOUT (else 5 s), both
    // checked by the bridge
    bridge_ = cfddem_bridge_open(nullptr, Pstream::myProcNo(), Pstream::nProcs(), 0);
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

    Info<< "cfddem: connected (run " << getEnv("CFDDEM_RUN_ID").c_str() << ", "
        << Pstream::nProcs() << " rank(s)): end time " << info_.end_time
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
    // The transport checks the message's kind, command and size against this rank's cells
    check(cfddem_bridge_receive_step(bridge_, &in_), "cfddem_bridge_receive_step");

    // Not a transport matter: dt <= 0 would run the fluid backwards or divide by zero in ddt
    if (in_.command == CFDDEM_CMD_ADVANCE && !(in_.dt > 0))
    {
        fail()
            << "step " << in_.step << " asks to advance by dt = " << in_.dt << " s"
            << exit(FatalError);
    }

    return in_;
}


void Foam::cfddemCoupling::copyVoidFraction(scalarField& eps) const
{
    forAll(eps, celli)
    {
        // d(eps U)/dt degenerates at eps = 0 and nothing downstream names the cell; cfddem
        // bounds eps from below (min_void_fraction)
        const scalar e = in_.void_fraction[celli];
        if (!(e > 0 && e <= 1 + 1e-9))
        {
            fail()
                << "step " << in_.step << " gives void fraction " << e << " in cell "
                << celli << " at " << mesh_.C()[celli] << "; it must be in (0, 1]"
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
    const double* f = in_.force_density;
    const double* K = in_.implicit_coefficient;
    const double* v = in_.particle_velocity;

    vectorField& fI = fExch.primitiveFieldRef();
    scalarField& KI = KExch.primitiveFieldRef();
    vectorField& UsI = Us.primitiveFieldRef();
    forAll(fI, celli)
    {
        fI[celli] = rRho*vector(f[3*celli], f[3*celli + 1], f[3*celli + 2]);
        KI[celli] = semiImplicit() ? rRho*K[celli] : 0;
        UsI[celli] =
            semiImplicit() ? vector(v[3*celli], v[3*celli + 1], v[3*celli + 2]) : vector::zero;

        // A non-finite source would only surface as a failed linear solve: name it here
        if
        (
            !std::isfinite(mag(fI[celli])) || !std::isfinite(KI[celli]) || KI[celli] < 0
         || !std::isfinite(mag(UsI[celli]))
        )
        {
            fail()
                << "step " << in_.step << " gives a non-finite (or negative K) exchange in"
                << " cell " << celli << " at " << mesh_.C()[celli] << ": F/rho "
                << fI[celli] << ", K/rho " << KI[celli] << ", particle velocity "
                << UsI[celli] << exit(FatalError);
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
    // The transport refuses a reply without a step and sizes it to this rank's cells
    CfddemStepOut out;
    check(cfddem_bridge_loan_reply(bridge_, &out), "cfddem_bridge_loan_reply");

    // Straight into shared memory, cell by cell in the rank's order
    forAll(U, celli)
    {
        for (direction d = 0; d < 3; ++d)
        {
            out.velocity[3*celli + d] = U[celli][d];
            out.pressure_gradient[3*celli + d] = gradp[celli][d];
            out.viscous_stress_divergence[3*celli + d] = divTau[celli][d];
        }
        out.pressure[celli] = p[celli];
    }

    check(cfddem_bridge_send_reply(bridge_, &report), "cfddem_bridge_send_reply");
}

// ************************************************************************* //
