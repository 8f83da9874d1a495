! errors.f90: errors cross into Fortran as the C library reports them: result codes, messages as
! Fortran strings, and a refused colour map. Prints "N passed, M failed" (tests/run.sh's summary).
program errors
    use dvr
    implicit none
    type(dvr_scene_desc) :: sd
    type(dvr_error) :: err
    type(dvr_tf_point) :: tf(DVR_TF_COLORMAP_MAX_POINTS)
    type(c_ptr) :: scene
    integer(c_size_t) :: n
    integer :: pass = 0, fail = 0

    call check(dvr_scene_create(sd, scene, err) == DVR_ERROR_INVALID_ARGUMENT, 'no grid: refused')
    call check(.not. c_associated(scene), 'no grid: no scene')
    call check(dvr_error_message(err) == 'scene: needs at least one grid', &
               'the message as a Fortran string: "' // dvr_error_message(err) // '"')
    call check(dvr_result_name(DVR_ERROR_IO) == 'i/o error', 'dvr_result_name')
    call check(dvr_tf_colormap_f('no-such-map', 0d0, 1d0, 0d0, 1d0, tf, n, err) &
               == DVR_ERROR_INVALID_ARGUMENT, 'an unknown colour map: refused')
    call check(index(dvr_error_message(err), 'no-such-map') > 0, 'its message names it')
    call check(dvr_tf_colormap_f('viridis', 2d0, 5d0, 0d0, 1d0, tf, n, err) == DVR_OK, 'viridis')
    call check(n >= 2 .and. n <= DVR_TF_COLORMAP_MAX_POINTS, 'viridis: a point count in range')
    call check(abs(tf(1)%value - 2d0) + abs(tf(n)%value - 5d0) < 1d-12, 'viridis: over [lo, hi]')
    print '(i0, a, i0, a)', pass, ' passed, ', fail, ' failed'
    if (fail > 0) stop 1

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
end program errors
