/*---------------------------------------------------------------------------*\
Class
    Foam::cfddemCoupling

Description
    The solver's side of the exchange with cfddem, through cfddem_bridge.h and nothing else:
    opens this rank's channels (the bridge takes the run id and the timeout from CFDDEM_RUN_ID and
    CFDDEM_TIMEOUT), sends the rank's mesh once, then per step receives the step in place, copies
    the void fraction and the exchange fields into the solver's volFields and writes the solver's
    fields straight into the loaned reply. Every failure is a FatalError through fail().

    The bridge and the transport behind it check sizes, commands, versions, the order of the
    calls and the peer's liveness; this class only checks the values the solver would otherwise
    run into silently or crash on.

SourceFiles
    cfddemCoupling.C

\*---------------------------------------------------------------------------*/

#ifndef cfddemCoupling_H
#define cfddemCoupling_H

#include "fvMesh.H"
#include "volFields.H"
#include "cfddem_bridge.h"

namespace Foam
{

class cfddemCoupling
{
    // Private data

        const fvMesh& mesh_;

        //- Mutable: closed by fail(), also from const members
        mutable CfddemBridge* bridge_;

        CfddemRunInfo info_;

        //- The step last received; its arrays live in cfddem's shared memory
        CfddemStepIn in_;


    // Private Member Functions

        //- Close the channels and start a FatalError message; the caller ends it with
        //  << exit(FatalError)
        Ostream& fail() const;

        //- fail() naming the call and the bridge's last error unless rc is CFDDEM_OK
        void check(const int32_t rc, const char* call) const;

        //- No copy
        cfddemCoupling(const cfddemCoupling&) = delete;
        void operator=(const cfddemCoupling&) = delete;


public:

    // Constructors

        //- Open the channels and send the mesh (the handshake); reads the run information
        explicit cfddemCoupling(const fvMesh& mesh);


    //- Destructor: closes the channels
    ~cfddemCoupling();


    // Member Functions

        //- What cfddem said at the handshake
        const CfddemRunInfo& info() const
        {
            return info_;
        }

        bool semiImplicit() const
        {
            return info_.semi_implicit != 0;
        }

        //- Wait for the next step; valid until reply()
        const CfddemStepIn& receive();

        //- The step's void fraction (at the END of the step) into the internal field of eps
        void copyVoidFraction(scalarField& eps) const;

        //- The step's exchange fields, divided by rho: F/rho, K/rho and the particles' velocity
        //  (K and the velocity only in a semi-implicit run; zero otherwise)
        void copyExchange
        (
            const dimensionedScalar& rho,
            volVectorField& fExch,
            volScalarField& KExch,
            volVectorField& Us
        ) const;

        //- Loan the reply, write the fields into it and send it with the costs
        void reply
        (
            const volVectorField& U,
            const volVectorField& gradp,
            const volVectorField& divTau,
            const volScalarField& p,
            const CfddemStepReport& report
        );
};

} // End namespace Foam

#endif
