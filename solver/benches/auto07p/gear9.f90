!---------------------------------------------------------------------------
! The 9-state test system of solver/benches/continuation.rs, for AUTO-07p:
! a supercritical Hopf normal form (x0, x1) in mu = PAR(1), coupled both ways
! to a stable chain of 7 linear states z:
!   x0' = mu x0 - 2 x1 - r^2 x0 + 0.1 z0 x1,  x1' = 2 x0 + mu x1 - r^2 x1 + 0.05 z6,
!   z0' = -z0 + x0^2,  zi' = -(1 + i/2) zi + 0.3 z(i-1)  (i = 1..6).
! U(1:2) = x0, x1; U(3:9) = z0..z6.
!---------------------------------------------------------------------------
SUBROUTINE FUNC(NDIM,U,ICP,PAR,IJAC,F,DFDU,DFDP)
  IMPLICIT NONE
  INTEGER, INTENT(IN) :: NDIM, ICP(*), IJAC
  DOUBLE PRECISION, INTENT(IN) :: U(NDIM), PAR(*)
  DOUBLE PRECISION, INTENT(OUT) :: F(NDIM)
  DOUBLE PRECISION, INTENT(INOUT) :: DFDU(NDIM,NDIM), DFDP(NDIM,*)
  DOUBLE PRECISION MU, R2
  INTEGER I

  MU = PAR(1)
  R2 = U(1)**2 + U(2)**2
  F(1) = MU*U(1) - 2.0D0*U(2) - R2*U(1) + 0.1D0*U(3)*U(2)
  F(2) = 2.0D0*U(1) + MU*U(2) - R2*U(2) + 0.05D0*U(9)
  F(3) = -U(3) + U(1)**2
  DO I = 1, 6
     F(3+I) = -(1.0D0 + 0.5D0*I)*U(3+I) + 0.3D0*U(2+I)
  END DO
END SUBROUTINE FUNC

SUBROUTINE STPNT(NDIM,U,PAR,T)
  IMPLICIT NONE
  INTEGER, INTENT(IN) :: NDIM
  DOUBLE PRECISION, INTENT(INOUT) :: U(NDIM), PAR(*)
  DOUBLE PRECISION, INTENT(IN) :: T

  PAR(1) = -0.5D0
  U(1:NDIM) = 0.0D0
END SUBROUTINE STPNT

SUBROUTINE BCND
END SUBROUTINE BCND
SUBROUTINE ICND
END SUBROUTINE ICND
SUBROUTINE FOPT
END SUBROUTINE FOPT
SUBROUTINE PVLS
END SUBROUTINE PVLS
