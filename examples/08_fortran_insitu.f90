! 08_fortran_insitu: the time loop of 06_insitu in Fortran, through the module dvr.
!
!     build/08_fortran_insitu [--move] [--steps N] [--every K] [--frames PREFIX] [--check]
!
! Dye carried by the potential flow past a cylinder, by semi-Lagrangian steps, on an overset pair:
! a Cartesian background grid with an IBLANK hole, held as the solver holds it (with a layer of
! ghost points on every side, passed whole: dvr renders the window inside it, nothing is copied),
! and an O-grid around the cylinder. Every K steps the scene takes the new values through
! dvr_scene_update_scalars (and, with --move, the heaving O-grid's points through
! dvr_scene_update_points) and writes PREFIX0000.png and on. With --check, the last frame is also
! rendered from a scene created anew from the same arrays, and the two images must be equal bit
! for bit (exit status 1 otherwise).
program fortran_insitu
    use, intrinsic :: iso_c_binding
    use, intrinsic :: iso_fortran_env, only: error_unit
    use dvr
    implicit none
    integer, parameter :: BI = 97, BJ = 65, BK = 9, OI = 73, OJ = 25, OK = BK, S = 400
    real(c_double), parameter :: X0 = -4, X1 = 8, Y0 = -4, Y1 = 4, Z0 = -1, Z1 = 1
    real(c_double), parameter :: R0 = 1, R1 = 2.5d0, AMP = 0.5d0, PI = 3.14159265358979323846d0
    real(c_float), target :: bx(0:BI + 1), by(0:BJ + 1), bz(0:BK + 1)
    real(c_float), target :: bs(0:BI + 1, 0:BJ + 1, 0:BK + 1, 2)   ! with ghost points
    integer(c_int), target :: hole(0:BI + 1, 0:BJ + 1, 0:BK + 1)
    real(c_float), target :: ox(OI, OJ, OK, 2), oy(OI, OJ, OK, 2), oz(OI, OJ, OK, 2)
    real(c_float), target :: os(OI, OJ, OK, 2)
    real(c_float), target :: rgba(4 * S * S), check(4 * S * S)
    real(c_double) :: cy(2), dt, d, x, y
    type(dvr_grid), target :: g(2)
    type(dvr_scene_desc) :: sd
    type(dvr_render_desc) :: rd
    type(dvr_tf_point), target :: tf(DVR_TF_COLORMAP_MAX_POINTS)
    type(dvr_image) :: image
    type(dvr_error) :: err
    type(c_ptr) :: scene, fresh
    integer(c_size_t) :: ntf
    integer :: i, j, k, step, steps, every, cur, sc, nargs, a, ios
    logical :: move, do_check
    character(len=4096) :: arg, val, prefix

    move = .false.; do_check = .false.; steps = 240; every = 20; prefix = 'insitu_f'
    nargs = command_argument_count()
    a = 1
    do while (a <= nargs)
        call get_command_argument(a, arg)
        select case (trim(arg))
        case ('--move'); move = .true.
        case ('--check'); do_check = .true.
        case ('--steps', '--every', '--frames')
            if (a == nargs) call usage()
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

    do i = 0, BI + 1
        bx(i) = real(X0 + (X1 - X0) * (i - 1) / (BI - 1), c_float)
    end do
    do j = 0, BJ + 1
        by(j) = real(Y0 + (Y1 - Y0) * (j - 1) / (BJ - 1), c_float)
    end do
    do k = 0, BK + 1
        bz(k) = real(Z0 + (Z1 - Z0) * (k - 1) / (BK - 1), c_float)
    end do
    bs = 0; os = 0
    do k = 0, BK + 1
        do j = 0, BJ + 1
            do i = 0, BI + 1
                x = bx(i); y = by(j)
                d = max(abs(y) - merge(AMP, 0d0, move), 0d0)
                hole(i, j, k) = merge(1, 0, sqrt(x * x + d * d) > R0 + 0.1d0)
                bs(i, j, k, 1) = dye0(x, y, real(bz(k), c_double))
            end do
        end do
    end do
    cy = 0
    call place(1, 0d0)
    cur = 1; sc = 1
    do k = 1, OK
        do j = 1, OJ
            do i = 1, OI
                os(i, j, k, 1) = dye0(real(ox(i, j, k, 1), c_double), &
                                      real(oy(i, j, k, 1), c_double), real(oz(i, j, k, 1), c_double))
            end do
        end do
    end do

    ! The background: the whole array with its ghost points, the grid being the window inside.
    g(1)%kind = DVR_GRID_RECTILINEAR
    g(1)%ni = BI; g(1)%nj = BJ; g(1)%nk = BK
    g(1)%array_dims = [BI + 2, BJ + 2, BK + 2]
    g(1)%array_first = [1, 1, 1]
    g(1)%x = c_loc(bx); g(1)%y = c_loc(by); g(1)%z = c_loc(bz)
    g(1)%scalar = c_loc(bs(0, 0, 0, 1)); g(1)%iblank = c_loc(hole)
    g(2)%kind = DVR_GRID_CURVILINEAR
    g(2)%ni = OI; g(2)%nj = OJ; g(2)%nk = OK
    g(2)%x = c_loc(ox(1, 1, 1, 1)); g(2)%y = c_loc(oy(1, 1, 1, 1)); g(2)%z = c_loc(oz(1, 1, 1, 1))
    g(2)%scalar = c_loc(os(1, 1, 1, 1))
    sd%grids = c_loc(g)
    sd%grid_count = 2
    if (dvr_scene_create(sd, scene, err) /= DVR_OK) call fail()
    if (dvr_tf_colormap_f('viridis', 0.05d0, 1d0, 0d0, 6d0, tf, ntf, err) /= DVR_OK) call fail()
    tf(1)%tau = 0
    rd%tf%points = c_loc(tf)
    rd%tf%point_count = ntf
    rd%view%rotate = [-35d0, 0d0, 0d0]
    rd%view%scale = 1.3d0
    rd%thread_count = 2
    image%width = S; image%height = S; image%rgba = c_loc(rgba)

    dt = 0.02d0
    do step = 1, steps
        if (move) then
            cur = 3 - cur
            call place(cur, AMP * sin(2 * PI * step * dt / 2))
        end if
        call advance(3 - cur)
        sc = 3 - sc
        if (mod(step, every) /= 0) cycle
        g(1)%scalar = c_loc(bs(0, 0, 0, sc))
        g(2)%scalar = c_loc(os(1, 1, 1, sc))
        if (dvr_scene_update_scalars(scene, 0_c_size_t, g(1)%scalar, err) /= DVR_OK) call fail()
        if (dvr_scene_update_scalars(scene, 1_c_size_t, g(2)%scalar, err) /= DVR_OK) call fail()
        if (move) then
            g(2)%x = c_loc(ox(1, 1, 1, cur)); g(2)%y = c_loc(oy(1, 1, 1, cur))
            g(2)%z = c_loc(oz(1, 1, 1, cur))
            if (dvr_scene_update_points(scene, 1_c_size_t, g(2)%x, g(2)%y, g(2)%z, err) /= DVR_OK) &
                call fail()
        end if
        if (dvr_render(scene, rd, image, c_null_ptr, err) /= DVR_OK) call fail()
        write (arg, '(a, i4.4, a)') trim(prefix), step / every - 1, '.png'
        if (dvr_image_write_png_f(image, [1.0_c_float, 1.0_c_float, 1.0_c_float], trim(arg), err) &
            /= DVR_OK) call fail()
        print '(a, i0, 2a)', 'frame ', step / every - 1, ' -> ', trim(arg)
    end do
    if (do_check) then
        if (dvr_scene_create(sd, fresh, err) /= DVR_OK) call fail()
        image%rgba = c_loc(check)
        if (dvr_render(fresh, rd, image, c_null_ptr, err) /= DVR_OK) call fail()
        call dvr_scene_destroy(fresh)
        if (any(transfer(rgba, 0_c_int, size(rgba)) /= transfer(check, 0_c_int, size(check)))) then
            write (error_unit, '(a)') '08_fortran_insitu: the updated scene renders differently'
            stop 1
        end if
        print '(a)', 'check: the updated scene and a new one render the same image, bit for bit'
    end if
    call dvr_scene_destroy(scene)

contains

    subroutine usage()
        write (error_unit, '(a)') 'usage: 08_fortran_insitu [--move] [--steps N] [--every K] ' // &
            '[--frames PREFIX] [--check]'
        stop 2
    end subroutine

    subroutine fail()
        write (error_unit, '(2a)') '08_fortran_insitu: ', dvr_error_message(err)
        stop 1
    end subroutine

    real(c_float) function dye0(px, py, pz)   ! five blobs upstream, thinner to the span's ends
        real(c_double), intent(in) :: px, py, pz
        real(c_double) :: v
        integer :: n
        v = 0
        do n = 0, 4
            v = v + exp(-((px + 2.8d0)**2 + (py - (-1.6d0 + 0.8d0 * n))**2) / 0.08d0)
        end do
        dye0 = real(v * exp(-pz * pz / 0.6d0), c_float)
    end function

    subroutine place(n, c)          ! the O-grid's points around (0, c), into buffer n
        integer, intent(in) :: n
        real(c_double), intent(in) :: c
        real(c_double) :: t, r
        cy(n) = c
        do k = 1, OK
            do j = 1, OJ
                do i = 1, OI
                    t = 2 * PI * (i - 1) / (OI - 1); r = R0 + (R1 - R0) * (j - 1) / (OJ - 1)
                    ox(i, j, k, n) = real(r * cos(t), c_float)
                    oy(i, j, k, n) = real(c + r * sin(t), c_float)
                    oz(i, j, k, n) = bz(k)
                end do
            end do
        end do
    end subroutine

    subroutine flow(c, px, py, u, v)    ! potential flow past the cylinder at (0, c), U = 1
        real(c_double), intent(in) :: c, px, py
        real(c_double), intent(out) :: u, v
        real(c_double) :: r2
        r2 = px * px + (py - c)**2
        if (r2 < R0 * R0) then
            u = 0; v = 0
        else
            u = 1 - R0 * R0 * (px * px - (py - c)**2) / (r2 * r2)
            v = -2 * R0 * R0 * px * (py - c) / (r2 * r2)
        end if
    end subroutine

    real(c_double) function lerp2(f, fi, fj)   ! f(1:, 1:) at fractional 1-based (fi, fj)
        real(c_float), intent(in) :: f(:, :)
        real(c_double), intent(in) :: fi, fj
        integer :: i0, j0
        real(c_double) :: p, q
        i0 = min(int(fi), size(f, 1) - 1); j0 = min(int(fj), size(f, 2) - 1)
        p = fi - i0; q = fj - j0
        lerp2 = (1 - q) * ((1 - p) * f(i0, j0) + p * f(i0 + 1, j0)) &
              + q * ((1 - p) * f(i0, j0 + 1) + p * f(i0 + 1, j0 + 1))
    end function

    ! The field of the last step at (px, py) in plane kk: the O-grid near the body, else the
    ! background.
    real(c_double) function donor(c, kk, px, py)
        real(c_double), intent(in) :: c, px, py
        integer, intent(in) :: kk
        real(c_double) :: r, t, fi, fj
        r = sqrt(px * px + (py - c)**2)
        donor = 0
        if (r < R0) return
        if (r < R1 - 0.2d0) then
            t = atan2(py - c, px)
            if (t < 0) t = t + 2 * PI
            donor = lerp2(os(:, :, kk, sc), 1 + t / (2 * PI) * (OI - 1), 1 + (r - R0) / (R1 - R0) * (OJ - 1))
            return
        end if
        fi = 1 + (px - X0) / (X1 - X0) * (BI - 1); fj = 1 + (py - Y0) / (Y1 - Y0) * (BJ - 1)
        if (fi < 1 .or. fj < 1 .or. fi > BI .or. fj > BJ) return
        donor = lerp2(bs(1:BI, 1:BJ, kk, sc), fi, fj)
    end function

    subroutine advance(old)    ! one step from the cylinder at cy(old) to cy(cur)
        integer, intent(in) :: old
        real(c_double) :: u, v, c0
        integer :: nw
        c0 = merge(cy(old), cy(cur), move)
        nw = 3 - sc
        do k = 1, BK
            do j = 1, BJ
                do i = 1, BI
                    call flow(cy(cur), real(bx(i), c_double), real(by(j), c_double), u, v)
                    bs(i, j, k, nw) = real(donor(c0, k, bx(i) - u * dt, by(j) - v * dt), c_float)
                end do
            end do
        end do
        do k = 1, OK
            do j = 1, OJ
                do i = 1, OI
                    call flow(cy(cur), real(ox(i, j, k, cur), c_double), real(oy(i, j, k, cur), c_double), u, v)
                    os(i, j, k, nw) = real(donor(c0, k, ox(i, j, k, cur) - u * dt, &
                                                oy(i, j, k, cur) - v * dt), c_float)
                end do
            end do
        end do
    end subroutine
end program fortran_insitu
