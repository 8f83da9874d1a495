! 07_fortran: the blunt fin from Fortran, through the module dvr (tools/dvr.f90).
!
!     build/07_fortran XYZ Q OUT.rgba
!
! Reads a single-grid Plot3D pair written as C binary, big-endian, single precision (NASA's blunt
! fin: ../shared/data/bluntfin/bluntfinxyz.bin and bluntfinq.bin) with Fortran's own stream I/O,
! renders the density (q1) with dvr's defaults (500x500, rotation -90,-10,0, the built-in transfer
! function) and writes the raw image as the command-line renderer's --rgba does: float32 RGBA,
! little-endian, rows bottom to top, premultiplied. Its bytes equal those of
!     build/dvr --xyz XYZ --q Q --rotate -90,-10,0 --rgba OUT.rgba
program fortran_bluntfin
    use, intrinsic :: iso_c_binding
    use, intrinsic :: iso_fortran_env, only: int8, int32, error_unit
    use dvr
    implicit none
    character(len=4096) :: xyz_path, q_path, out_path
    integer(int32) :: dims(3), qdims(3)
    real(c_float), allocatable, target :: xyz(:), q(:)
    real(c_float), allocatable, target :: rgba(:)
    type(dvr_grid), target :: grid(1)
    type(dvr_scene_desc) :: sd
    type(dvr_render_desc) :: rd
    type(dvr_tf_point), target :: tf(DVR_TF_DEFAULT_POINT_COUNT)
    type(dvr_image) :: image
    type(dvr_error) :: err
    type(c_ptr) :: scene
    integer :: n, unit, ios

    if (command_argument_count() /= 3) then
        write (error_unit, '(a)') 'usage: 07_fortran XYZ Q OUT.rgba'
        stop 2
    end if
    call get_command_argument(1, xyz_path)
    call get_command_argument(2, q_path)
    call get_command_argument(3, out_path)

    ! The grid: ni nj nk, then x, y and z, each ni*nj*nk values with i fastest.
    open (newunit=unit, file=trim(xyz_path), access='stream', form='unformatted', &
          status='old', action='read', iostat=ios)
    if (ios /= 0) call fail('cannot open ' // trim(xyz_path))
    call read_be_int(unit, dims)
    n = dims(1) * dims(2) * dims(3)
    allocate(xyz(3 * n))
    call read_be_real(unit, xyz)
    close (unit)

    ! The solution: ni nj nk, mach alpha re time, then q1 .. q5 (density first).
    open (newunit=unit, file=trim(q_path), access='stream', form='unformatted', &
          status='old', action='read', iostat=ios)
    if (ios /= 0) call fail('cannot open ' // trim(q_path))
    call read_be_int(unit, qdims)
    if (any(qdims /= dims)) call fail('the solution does not match the grid')
    allocate(q(4 + n))
    call read_be_real(unit, q)
    close (unit)

    ! Nothing is copied: the grid points at the arrays (which have the TARGET attribute).
    grid(1)%kind = DVR_GRID_CURVILINEAR
    grid(1)%type = DVR_TYPE_FLOAT32
    grid(1)%ni = dims(1)
    grid(1)%nj = dims(2)
    grid(1)%nk = dims(3)
    grid(1)%x = c_loc(xyz(1))
    grid(1)%y = c_loc(xyz(n + 1))
    grid(1)%z = c_loc(xyz(2 * n + 1))
    grid(1)%scalar = c_loc(q(5))
    sd%grids = c_loc(grid)
    sd%grid_count = 1
    if (dvr_scene_create(sd, scene, err) /= DVR_OK) call fail(dvr_error_message(err))

    call dvr_tf_default(scene, tf)
    rd%tf%points = c_loc(tf)
    rd%tf%point_count = DVR_TF_DEFAULT_POINT_COUNT
    rd%view%rotate = [-90d0, -10d0, 0d0]
    allocate(rgba(4 * 500 * 500))
    image%width = 500
    image%height = 500
    image%rgba = c_loc(rgba)
    if (dvr_render(scene, rd, image, c_null_ptr, err) /= DVR_OK) call fail(dvr_error_message(err))
    call dvr_scene_destroy(scene)

    open (newunit=unit, file=trim(out_path), access='stream', form='unformatted', &
          status='replace', action='write', iostat=ios)
    if (ios /= 0) call fail('cannot create ' // trim(out_path))
    call write_le_real(unit, rgba)
    close (unit)

contains

    subroutine fail(message)
        character(len=*), intent(in) :: message
        write (error_unit, '(2a)') '07_fortran: ', message
        stop 1
    end subroutine

    ! Reverses each group of four bytes: big-endian to the host's order, or back.
    subroutine swap4(b)
        integer(int8), intent(inout) :: b(:)
        integer :: i
        do i = 1, size(b), 4
            b(i:i + 3) = b(i + 3:i:-1)
        end do
    end subroutine

    logical function host_is_little()
        host_is_little = all(transfer(1_int32, [0_int8, 0_int8, 0_int8, 0_int8]) &
                             == [1_int8, 0_int8, 0_int8, 0_int8])
    end function

    subroutine read_be_int(unit, v)
        integer, intent(in) :: unit
        integer(int32), intent(out) :: v(:)
        integer(int8) :: b(4 * size(v))
        integer :: ios
        read (unit, iostat=ios) b
        if (ios /= 0) call fail('the file ends early')
        if (host_is_little()) call swap4(b)
        v = transfer(b, v)
    end subroutine

    subroutine read_be_real(unit, v)
        integer, intent(in) :: unit
        real(c_float), intent(out) :: v(:)
        integer(int8), allocatable :: b(:)
        integer :: ios
        allocate(b(4 * size(v)))
        read (unit, iostat=ios) b
        if (ios /= 0) call fail('the file ends early')
        if (host_is_little()) call swap4(b)
        v = transfer(b, v)
    end subroutine

    subroutine write_le_real(unit, v)
        integer, intent(in) :: unit
        real(c_float), intent(in) :: v(:)
        integer(int8), allocatable :: b(:)
        allocate(b(4 * size(v)))
        b = transfer(v, b)
        if (.not. host_is_little()) call swap4(b)
        write (unit) b
    end subroutine
end program fortran_bluntfin
