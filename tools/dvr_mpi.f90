! dvr_mpi.f90 - the Fortran module of tools/dvr_mpi.h (sort-last rendering over MPI).
!
! Uses the module dvr (tools/dvr.f90) for the types. The communicator is Fortran's (an integer,
! MPI_COMM_WORLD from mpif.h or the mpi module, or comm%MPI_VAL with mpi_f08); the scene handle
! is a type(c_ptr). Compile dvr.h with dvr_mpi.h once as C, with the MPI compiler:
!
!     printf '#include "dvr.h"\n#include "tools/dvr_mpi.h"\n' > dvr_mpi_c.c
!     mpicc -std=c99 -O2 -DDVR_IMPLEMENTATION -I. -c dvr_mpi_c.c
!     mpifort -O2 tools/dvr.f90 tools/dvr_mpi.f90 app.f90 dvr_mpi_c.o -lm -lpthread
module dvr_mpi
    use, intrinsic :: iso_c_binding
    use dvr
    implicit none

    type, bind(C) :: dvr_mpi_stats
        real(c_double) :: box(6) = 0
        integer(c_int64_t) :: cells_sent = 0, cells_kept = 0
        integer(c_size_t) :: bytes_sent = 0, bytes_received = 0, composite_bytes_sent = 0
        real(c_double) :: seconds_decompose = 0, seconds_migrate = 0, seconds_scene = 0
        real(c_double) :: seconds_render = 0, seconds_composite = 0
        real(c_double) :: seconds_render_max = 0, seconds_render_mean = 0
        real(c_double) :: seconds_rebalance = 0
        integer(c_int64_t) :: rebalances = 0
    end type

    ! how dvr_mpi_render composites (dvr_mpi_set_compositing): the same on every rank
    integer(c_int), parameter :: DVR_MPI_BINARY_SWAP = 0, DVR_MPI_DIRECT_SEND = 1

    interface
        ! grids: c_loc of this rank's type(dvr_grid), target :: g(n) (any n, 0 too); desc:
        ! c_null_ptr or c_loc of a type(dvr_scene_desc) (its grids are ignored). Collective.
        function dvr_mpi_scene_create(comm, grids, grid_count, desc, scene, err) &
                bind(C, name="dvr_mpi_scene_create_f")
            import :: c_int, c_ptr, c_size_t, dvr_error
            integer(c_int), value :: comm
            type(c_ptr), value :: grids
            integer(c_size_t), value :: grid_count
            type(c_ptr), value :: desc
            type(c_ptr), intent(out) :: scene
            type(dvr_error), intent(inout) :: err
            integer(c_int) :: dvr_mpi_scene_create
        end function

        ! image: c_loc of a type(dvr_image) on the root (c_null_ptr elsewhere); stats: c_null_ptr
        ! or c_loc of a type(dvr_mpi_stats). Collective.
        function dvr_mpi_render(scene, desc, image, root, stats, err) bind(C, name="dvr_mpi_render")
            import :: c_int, c_ptr, dvr_render_desc, dvr_error
            type(c_ptr), value :: scene
            type(dvr_render_desc), intent(in) :: desc
            type(c_ptr), value :: image
            integer(c_int), value :: root
            type(c_ptr), value :: stats
            type(dvr_error), intent(inout) :: err
            integer(c_int) :: dvr_mpi_render
        end function

        ! scalars: c_null_ptr (the same arrays, new contents) or c_loc of a type(c_ptr) :: s(n),
        ! one per grid this rank passed. Collective.
        function dvr_mpi_update_scalars(scene, scalars, stats, err) bind(C, name="dvr_mpi_update_scalars")
            import :: c_int, c_ptr, dvr_error
            type(c_ptr), value :: scene
            type(c_ptr), value :: scalars
            type(c_ptr), value :: stats
            type(dvr_error), intent(inout) :: err
            integer(c_int) :: dvr_mpi_update_scalars
        end function

        subroutine dvr_mpi_set_compositing(scene, how) bind(C, name="dvr_mpi_set_compositing")
            import :: c_int, c_ptr
            type(c_ptr), value :: scene
            integer(c_int), value :: how
        end subroutine

        ! cost: c_null_ptr (each rank's processor time in the last render) or c_loc of a
        ! real(c_double), target :: cost(P), the same on every rank; stats: c_null_ptr or c_loc
        ! of a type(dvr_mpi_stats). Collective; the grids' arrays must still be valid.
        function dvr_mpi_rebalance(scene, cost, stats, err) bind(C, name="dvr_mpi_rebalance")
            import :: c_int, c_ptr, dvr_error
            type(c_ptr), value :: scene
            type(c_ptr), value :: cost
            type(c_ptr), value :: stats
            type(dvr_error), intent(inout) :: err
            integer(c_int) :: dvr_mpi_rebalance
        end function

        ! rebalance before a render when the last one's slowest rank took over threshold times
        ! the mean (0: never); the same on every rank
        subroutine dvr_mpi_set_rebalance(scene, threshold) bind(C, name="dvr_mpi_set_rebalance")
            import :: c_ptr, c_double
            type(c_ptr), value :: scene
            real(c_double), value :: threshold
        end subroutine

        subroutine dvr_mpi_scene_destroy(scene) bind(C, name="dvr_mpi_scene_destroy")
            import :: c_ptr
            type(c_ptr), value :: scene
        end subroutine
    end interface
end module dvr_mpi
