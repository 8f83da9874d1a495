! 08_fortran_insitu: the time loop of 06_insitu in Fortran, through the module dvr.
!     build/08_fortran_insitu [--move] [--steps N] [--every K] [--frames PREFIX] [--check]
! The background grid is held as a solver holds it, with a layer of ghost points on every side,
! and passed whole: dvr renders the window inside it, nothing is copied. Every K steps the scene
! takes the new values through dvr_scene_update_scalars (with --move, the heaving O-grid's points
! through dvr_scene_update_points) and writes PREFIX0000.png and on. With --check the last frame
! is also rendered from a scene created anew from the same arrays; the two images must be equal
! bit for bit (else an error stop). The cylinder's wall is not drawn here.
program fortran_insitu
    use, intrinsic :: iso_c_binding
    use, intrinsic :: iso_fortran_env, only: error_unit
    use dvr
    implicit none
    integer, parameter :: BI = 73, BJ = 65, BK = 9, OI = 73, OJ = 25, OK = BK, S = 400
    real(c_double), parameter :: X0 = -4, X1 = 5, Y0 = -4, Y1 = 4, Z0 = -1, Z1 = 1, R0 = 1
    real(c_double), parameter :: R1 = 2.5d0, AMP = 0.5d0, PI = 3.14159265358979323846d0
    real(c_float), target :: bx(0:BI + 1), by(0:BJ + 1), bz(0:BK + 1)
    real(c_float), target :: bs(0:BI + 1, 0:BJ + 1, 0:BK + 1, 2)      ! with ghost points
    integer(c_int), target :: hole(0:BI + 1, 0:BJ + 1, 0:BK + 1)
    real(c_float), target :: ox(OI, OJ, OK, 2), oy(OI, OJ, OK, 2), oz(OI, OJ, OK, 2)
    real(c_float), target :: os(OI, OJ, OK, 2), rgba(4 * S * S), check(4 * S * S)
    real(c_double) :: cy(2), dt = 0.02d0
    type(dvr_grid), target :: g(2)
    type(dvr_scene_desc) :: sd
    type(dvr_render_desc) :: rd
    type(dvr_tf_point), target :: tf(DVR_TF_COLORMAP_MAX_POINTS)
    type(dvr_image) :: image
    type(dvr_error) :: err
    type(c_ptr) :: scene, fresh
    integer(c_size_t) :: ntf
    integer :: i, j, k, step, steps = 240, every = 20, cur = 1, sc = 1, a = 1, ios
    logical :: move = .false., do_check = .false.
    character(len=4096) :: arg, val, prefix = 'insitu_f'

    do while (a <= command_argument_count())
        call get_command_argument(a, arg)
        select case (trim(arg))
        case ('--move'); move = .true.
        case ('--check'); do_check = .true.
        case ('--steps', '--every', '--frames')
            if (a == command_argument_count()) call usage()
            call get_command_argument(a + 1, val)
            ios = 0
            if (arg == '--steps') read (val, *, iostat=ios) steps
            if (arg == '--every') read (val, *, iostat=ios) every
            if (arg == '--frames') prefix = val
            if (ios /= 0) call usage()
            a = a + 1
        case default; call usage()
        end select
        a = a + 1
    end do
    if (steps < 1 .or. every < 1) call usage()

    bx = [(real(X0 + (X1 - X0) * (i - 1) / (BI - 1), c_float), i = 0, BI + 1)]
    by = [(real(Y0 + (Y1 - Y0) * (j - 1) / (BJ - 1), c_float), j = 0, BJ + 1)]
    bz = [(real(Z0 + (Z1 - Z0) * (k - 1) / (BK - 1), c_float), k = 0, BK + 1)]
    bs = 0; cy = 0
    ! The hole: background points within R0 + 0.1 of any place the cylinder's axis visits.
    do k = 0, BK + 1; do j = 0, BJ + 1; do i = 0, BI + 1
        hole(i, j, k) = merge(1, 0, hypot(real(bx(i), c_double), &
                              max(abs(by(j)) - merge(AMP, 0d0, move), 0d0)) > R0 + 0.1d0)
        bs(i, j, k, 1) = dye0(real(bx(i), c_double), real(by(j), c_double), real(bz(k), c_double))
    end do; end do; end do
    call place(1, 0d0)
    do k = 1, OK; do j = 1, OJ; do i = 1, OI
        os(i, j, k, 1) = dye0(real(ox(i, j, k, 1), c_double), real(oy(i, j, k, 1), c_double), &
                              real(oz(i, j, k, 1), c_double))
    end do; end do; end do

    ! The background: the whole array with its ghost points; the grid is the window inside.
    g(1)%kind = DVR_GRID_RECTILINEAR; g(1)%ni = BI; g(1)%nj = BJ; g(1)%nk = BK
    g(1)%array_dims = [BI + 2, BJ + 2, BK + 2]; g(1)%array_first = [1, 1, 1]
    g(1)%x = c_loc(bx); g(1)%y = c_loc(by); g(1)%z = c_loc(bz)
    g(1)%scalar = c_loc(bs(0, 0, 0, 1)); g(1)%iblank = c_loc(hole)
    g(2)%kind = DVR_GRID_CURVILINEAR; g(2)%ni = OI; g(2)%nj = OJ; g(2)%nk = OK
    g(2)%x = c_loc(ox(1, 1, 1, 1)); g(2)%y = c_loc(oy(1, 1, 1, 1)); g(2)%z = c_loc(oz(1, 1, 1, 1))
    g(2)%scalar = c_loc(os(1, 1, 1, 1))
    sd%grids = c_loc(g); sd%grid_count = 2
    if (dvr_scene_create(sd, scene, err) /= DVR_OK) call fail()
    if (dvr_tf_colormap_f('viridis', 0.02d0, 0.45d0, 0d0, 8d0, tf, ntf, err) /= DVR_OK) call fail()
    rd%tf%points = c_loc(tf); rd%tf%point_count = ntf; rd%thread_count = 2
    rd%view%rotate = [-35d0, 0d0, 0d0]; rd%view%scale = 1.3d0
    image%width = S; image%height = S; image%rgba = c_loc(rgba)

    do step = 1, steps
        if (move) cur = 3 - cur
        if (move) call place(cur, AMP * sin(2 * PI * step * dt / 2))
        call advance(merge(3 - cur, cur, move))
        sc = 3 - sc
        if (mod(step, every) /= 0) cycle
        g(1)%scalar = c_loc(bs(0, 0, 0, sc))
        g(2)%scalar = c_loc(os(1, 1, 1, sc))
        if (dvr_scene_update_scalars(scene, 0_c_size_t, g(1)%scalar, err) /= DVR_OK) call fail()
        if (dvr_scene_update_scalars(scene, 1_c_size_t, g(2)%scalar, err) /= DVR_OK) call fail()
        g(2)%x = c_loc(ox(1, 1, 1, cur)); g(2)%y = c_loc(oy(1, 1, 1, cur)); g(2)%z = c_loc(oz(1, 1, 1, cur))
        if (move) then
            if (dvr_scene_update_points(scene, 1_c_size_t, g(2)%x, g(2)%y, g(2)%z, err) /= DVR_OK) call fail()
        end if
        if (dvr_render(scene, rd, image, c_null_ptr, err) /= DVR_OK) call fail()
        write (arg, '(a, i4.4, a)') trim(prefix), step / every - 1, '.png'
        if (dvr_image_write_png_f(image, [1.0_c_float, 1.0_c_float, 1.0_c_float], trim(arg), err) &
            /= DVR_OK) call fail()
        print '(a, i0, 2a)', 'frame ', step / every - 1, ' -> ', trim(arg)
    end do
    if (do_check) then
        image%rgba = c_loc(check)
        if (dvr_scene_create(sd, fresh, err) /= DVR_OK) call fail()
        if (dvr_render(fresh, rd, image, c_null_ptr, err) /= DVR_OK) call fail()
        call dvr_scene_destroy(fresh)
        if (any(transfer(rgba, 0_c_int, size(rgba)) /= transfer(check, 0_c_int, size(check)))) &
            error stop '08_fortran_insitu: the updated scene renders differently'
        print '(a)', 'check: the updated scene and a new one render the same image, bit for bit'
    end if
    call dvr_scene_destroy(scene)

contains

    subroutine usage()
        write (error_unit, '(a)') 'usage: 08_fortran_insitu [--move] [--steps N] [--every K] [--frames P] [--check]'
        stop 2
    end subroutine

    subroutine fail()
        write (error_unit, '(2a)') '08_fortran_insitu: ', dvr_error_message(err)
        stop 1
    end subroutine

    pure real(c_float) function dye0(px, py, pz)     ! five blobs upstream, thinner at the ends
        real(c_double), intent(in) :: px, py, pz
        integer :: n
        dye0 = real(sum([(exp(-((px + 2.8d0)**2 + (py + 1.6d0 - 0.8d0 * n)**2) / 0.08d0), n = 0, 4)]) &
                    * exp(-pz * pz / 0.6d0), c_float)
    end function

    subroutine place(n, c)          ! the O-grid's points around (0, c), into buffer n
        integer, intent(in) :: n
        real(c_double), intent(in) :: c
        real(c_double) :: t, r
        cy(n) = c
        do k = 1, OK; do j = 1, OJ; do i = 1, OI
            t = 2 * PI * (i - 1) / (OI - 1); r = R0 + (R1 - R0) * (j - 1) / (OJ - 1)
            ox(i, j, k, n) = real(r * cos(t), c_float)
            oy(i, j, k, n) = real(c + r * sin(t), c_float)
            oz(i, j, k, n) = bz(k)
        end do; end do; end do
    end subroutine

    pure real(c_double) function lerp2(f, fi, fj)   ! f(1:, 1:) at fractional 1-based (fi, fj)
        real(c_float), intent(in) :: f(:, :)
        real(c_double), intent(in) :: fi, fj
        integer :: i0, j0
        i0 = min(int(fi), size(f, 1) - 1); j0 = min(int(fj), size(f, 2) - 1)
        lerp2 = (1 - (fj - j0)) * ((1 - (fi - i0)) * f(i0, j0) + (fi - i0) * f(i0 + 1, j0)) &
              + (fj - j0) * ((1 - (fi - i0)) * f(i0, j0 + 1) + (fi - i0) * f(i0 + 1, j0 + 1))
    end function

    ! The dye of the last step at (px, py) in plane kk, for the cylinder at (0, c): from the O-grid
    ! near the body, else from the background.
    real(c_double) function donor(c, kk, px, py)
        real(c_double), intent(in) :: c, px, py
        integer, intent(in) :: kk
        real(c_double) :: r, t, fi, fj
        r = hypot(px, py - c); t = modulo(atan2(py - c, px), 2 * PI)
        donor = 0
        if (r < R0) return
        if (r < R1 - 0.2d0) then
            donor = lerp2(os(:, :, kk, sc), 1 + t / (2 * PI) * (OI - 1), 1 + (r - R0) / (R1 - R0) * (OJ - 1))
            return
        end if
        fi = 1 + (px - X0) / (X1 - X0) * (BI - 1); fj = 1 + (py - Y0) / (Y1 - Y0) * (BJ - 1)
        if (fi >= 1 .and. fj >= 1 .and. fi <= BI .and. fj <= BJ) donor = lerp2(bs(1:BI, 1:BJ, kk, sc), fi, fj)
    end function

    ! One step: the velocity of the potential flow (U = 1) past the cylinder where it is now, the
    ! departure points looked up where it was (buffer old).
    subroutine advance(old)
        integer, intent(in) :: old
        real(c_double) :: u(2)
        do k = 1, BK; do j = 1, BJ; do i = 1, BI
            u = flow(real(bx(i), c_double), real(by(j), c_double))
            bs(i, j, k, 3 - sc) = real(donor(cy(old), k, bx(i) - u(1) * dt, by(j) - u(2) * dt), c_float)
        end do; end do; end do
        do k = 1, OK; do j = 1, OJ; do i = 1, OI
            u = flow(real(ox(i, j, k, cur), c_double), real(oy(i, j, k, cur), c_double))
            os(i, j, k, 3 - sc) = real(donor(cy(old), k, ox(i, j, k, cur) - u(1) * dt, &
                                             oy(i, j, k, cur) - u(2) * dt), c_float)
        end do; end do; end do
    end subroutine

    pure function flow(x, y) result(u)
        real(c_double), intent(in) :: x, y
        real(c_double) :: u(2), q
        q = x * x + (y - cy(cur))**2
        u = 0
        if (q >= R0 * R0) u = [1 - R0 * R0 * (x * x - (y - cy(cur))**2) / q**2, -2 * R0 * R0 * x * (y - cy(cur)) / q**2]
    end function
end program fortran_insitu
