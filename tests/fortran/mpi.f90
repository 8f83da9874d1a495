! mpi.f90: the MPI module from Fortran. Each rank holds one small warped block (they overlap);
! the distributed image equals rank 0's render of all the blocks on one node to 1e-5, before and
! after a scalar time step (dvr_mpi_update_scalars), by binary swap and by direct send, and after
! rebalancing (dvr_mpi_rebalance). Prints
! "N passed, M failed" on rank 0.
program fortran_mpi
    use, intrinsic :: iso_c_binding
    use dvr
    use dvr_mpi
    use mpi
    implicit none
    integer, parameter :: N = 9, W = 48, H = 40
    real(c_float), allocatable, target :: xyz(:, :, :, :, :)        ! (N, N, N, 4, block)
    type(dvr_grid), allocatable, target :: g(:)
    type(dvr_tf_point), target :: tf(2)
    type(dvr_render_desc) :: rd
    type(dvr_image), target :: im
    type(dvr_scene_desc) :: sd
    type(dvr_error) :: err
    type(c_ptr) :: ms, one
    real(c_float), target :: a(4 * W * H), b(4 * W * H)
    real(c_double), allocatable, target :: cost(:)
    type(dvr_mpi_stats), target :: st
    integer :: rank, size, ierr, i, j, k, q, pass = 0, fail = 0, step

    call MPI_Init(ierr)
    call MPI_Comm_rank(MPI_COMM_WORLD, rank, ierr)
    call MPI_Comm_size(MPI_COMM_WORLD, size, ierr)
    allocate(xyz(N, N, N, 4, size), g(size))
    do q = 1, size
        do k = 1, N; do j = 1, N; do i = 1, N
            xyz(i, j, k, 1, q) = real((i - 1) / (N - 1.0) + 0.4 * (q - 1) + 0.03 * sin(real(j)), c_float)
            xyz(i, j, k, 2, q) = real((j - 1) / (N - 1.0), c_float)
            xyz(i, j, k, 3, q) = real((k - 1) / (N - 1.0) + 0.1 * (q - 1), c_float)
            xyz(i, j, k, 4, q) = real(sin(3.0 * i / N) * cos(2.0 * j / N) + k / real(N), c_float)
        end do; end do; end do
        g(q)%kind = DVR_GRID_CURVILINEAR
        g(q)%ni = N; g(q)%nj = N; g(q)%nk = N
        g(q)%x = c_loc(xyz(1, 1, 1, 1, q)); g(q)%y = c_loc(xyz(1, 1, 1, 2, q))
        g(q)%z = c_loc(xyz(1, 1, 1, 3, q)); g(q)%scalar = c_loc(xyz(1, 1, 1, 4, q))
    end do
    tf(1) = dvr_tf_point(-1d0, 0.1d0, 0.3d0, 1d0, 2d0)
    tf(2) = dvr_tf_point(2d0, 1d0, 0.4d0, 0.1d0, 6d0)
    rd%tf%points = c_loc(tf); rd%tf%point_count = 2
    rd%view%rotate = [20d0, -30d0, 0d0]
    rd%segment_rule = DVR_SEGMENT_RULE_EXACT
    rd%transparency_epsilon = -1
    im%width = W; im%height = H; im%rgba = c_loc(a)
    call check(dvr_mpi_scene_create(MPI_COMM_WORLD, c_loc(g(rank + 1)), 1_c_size_t, c_null_ptr, ms, err) &
               == DVR_OK, 'dvr_mpi_scene_create: ' // dvr_error_message(err))
    do step = 0, 3
        if (step == 2) call dvr_mpi_set_compositing(ms, DVR_MPI_DIRECT_SEND)
        if (step == 3) then                  ! rebalanced by given costs: rank 0 four times dearer
            allocate(cost(size))
            cost = 1
            cost(1) = 4
            call check(dvr_mpi_rebalance(ms, c_loc(cost), c_loc(st), err) == DVR_OK .and. st%rebalances == 1, &
                       'dvr_mpi_rebalance: ' // dvr_error_message(err))
        end if
        if (step == 1) then                  ! a time step: every rank updates every block alike
            xyz(:, :, :, 4, :) = 0.7 * xyz(:, :, :, 4, :) + 0.2
            call check(dvr_mpi_update_scalars(ms, c_null_ptr, c_null_ptr, err) == DVR_OK, 'update')
        end if
        call check(dvr_mpi_render(ms, rd, merge(c_loc(im), c_null_ptr, rank == 0), 0, c_null_ptr, err) &
                   == DVR_OK, 'dvr_mpi_render: ' // dvr_error_message(err))
        if (rank == 0) then
            sd%grids = c_loc(g); sd%grid_count = int(size, c_size_t)
            call check(dvr_scene_create(sd, one, err) == DVR_OK, 'one node')
            im%rgba = c_loc(b)
            call check(dvr_render(one, rd, im, c_null_ptr, err) == DVR_OK, 'one node render')
            im%rgba = c_loc(a)
            call dvr_scene_destroy(one)
            call check(maxval(abs(a - b)) <= 1e-5 .and. sum(b) > 1, 'the distributed image is one node''s')
        end if
    end do
    call dvr_mpi_scene_destroy(ms)
    call MPI_Reduce(pass, i, 1, MPI_INTEGER, MPI_SUM, 0, MPI_COMM_WORLD, ierr)
    call MPI_Reduce(fail, j, 1, MPI_INTEGER, MPI_SUM, 0, MPI_COMM_WORLD, ierr)
    if (rank == 0) print '(i0, a, i0, a)', i, ' passed, ', j, ' failed'
    call MPI_Finalize(ierr)

contains

    subroutine check(ok, what)
        logical, intent(in) :: ok
        character(len=*), intent(in) :: what
        if (ok) then
            pass = pass + 1
        else
            fail = fail + 1
            print '(2a)', 'FAIL: ', what
        end if
    end subroutine
end program fortran_mpi
