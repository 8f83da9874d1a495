! dvr.f90 - the Fortran 2003 module of dvr.h (ISO_C_BINDING).
!
! Every public type of dvr.h as a bind(C) derived type with the same fields, every zero by
! default (dvr.h's convention: a zero field means its default), and an interface for every
! public function under its C name. A grid points at the caller's arrays: give them the TARGET
! attribute and pass c_loc(x); nothing is copied, so they must outlive the scene. Fortran arrays
! are column-major, so x(ni, nj, nk) is exactly dvr.h's layout (i fastest); a block with ghost
! layers, x(1-g:ni+g, ...), is passed whole, with array_dims and array_first naming the window.
!
!     cc -std=c99 -O2 -DDVR_IMPLEMENTATION -DDVR_PNG -I/usr/include/stb -c -x c dvr.h -o dvr.o
!     gfortran -O2 dvr.f90 app.f90 dvr.o -lm -lpthread
!
! (-DDVR_PNG and the stb include path only for dvr_image_write_png; without them it returns
! DVR_ERROR_UNSUPPORTED.) Strings: dvr_error_message(err) and dvr_result_name(code) return
! Fortran strings; names passed to dvr.h end in c_null_char, which dvr_tf_colormap_f and
! dvr_image_write_png_f add for you. Indices passed to dvr.h (grid numbers) are 0-based, as in C.
module dvr
    use, intrinsic :: iso_c_binding
    implicit none

    ! dvr_result
    integer(c_int), parameter :: DVR_OK = 0, DVR_ERROR_INVALID_ARGUMENT = 1, &
        DVR_ERROR_OUT_OF_MEMORY = 2, DVR_ERROR_IO = 3, DVR_ERROR_FORMAT = 4, &
        DVR_ERROR_UNSUPPORTED = 5, DVR_ERROR_LIMIT = 6, DVR_ERROR_CANCELLED = 7
    ! dvr_type, dvr_grid_kind, dvr_cell_type, dvr_index_type
    integer(c_int), parameter :: DVR_TYPE_FLOAT32 = 0, DVR_TYPE_FLOAT64 = 1
    integer(c_int), parameter :: DVR_GRID_CURVILINEAR = 1, DVR_GRID_RECTILINEAR = 2, &
        DVR_GRID_UNSTRUCTURED = 3, DVR_GRID_POLYHEDRAL = 4, DVR_GRID_SURFACE = 5
    integer(c_signed_char), parameter :: DVR_CELL_TETRA = 10_c_signed_char, &
        DVR_CELL_HEXAHEDRON = 12_c_signed_char, DVR_CELL_WEDGE = 13_c_signed_char, &
        DVR_CELL_PYRAMID = 14_c_signed_char
    integer(c_int), parameter :: DVR_INDEX_INT32 = 0, DVR_INDEX_INT64 = 1
    ! dvr_hierarchy, dvr_projection, dvr_transform
    integer(c_int), parameter :: DVR_HIERARCHY_ON_DEMAND = 0, DVR_HIERARCHY_AT_CREATE = 1
    integer(c_int), parameter :: DVR_PROJECTION_PERSPECTIVE = 0, DVR_PROJECTION_ORTHOGRAPHIC = 1
    integer(c_int), parameter :: DVR_TRANSFORM_STABLE = 0, DVR_TRANSFORM_STABLE_FLOAT = 1, &
        DVR_TRANSFORM_STANDARD = 2
    ! dvr_segment_rule, dvr_preview, dvr_preview_measure
    integer(c_int), parameter :: DVR_SEGMENT_RULE_DEFAULT = 0, DVR_SEGMENT_RULE_AVERAGE = 1, &
        DVR_SEGMENT_RULE_EXACT = 2, DVR_SEGMENT_RULE_TABLE = 3
    integer(c_int), parameter :: DVR_PREVIEW_OFF = 0, DVR_PREVIEW_MIXED = 1, DVR_PREVIEW_MODELS = 2
    integer(c_int), parameter :: DVR_PREVIEW_SCALAR = 0, DVR_PREVIEW_OPTICAL = 1
    ! sizes of the arrays some functions fill
    integer, parameter :: DVR_TF_DEFAULT_POINT_COUNT = 16, DVR_TF_COLORMAP_MAX_POINTS = 32

    type, bind(C) :: dvr_error
        integer(c_int) :: code = 0
        character(kind=c_char) :: message(512) = c_null_char
    end type

    type, bind(C) :: dvr_allocator
        type(c_funptr) :: alloc = c_null_funptr
        type(c_funptr) :: free = c_null_funptr
        type(c_ptr) :: user = c_null_ptr
    end type

    type, bind(C) :: dvr_grid
        integer(c_int) :: kind = 0
        integer(c_int) :: type = DVR_TYPE_FLOAT32
        integer(c_int) :: ni = 0, nj = 0, nk = 0
        type(c_ptr) :: x = c_null_ptr, y = c_null_ptr, z = c_null_ptr
        type(c_ptr) :: scalar = c_null_ptr
        type(c_ptr) :: iblank = c_null_ptr
        integer(c_int) :: array_dims(3) = 0
        integer(c_int) :: array_first(3) = 0
        integer(c_size_t) :: point_count = 0
        integer(c_int) :: index_type = DVR_INDEX_INT32
        integer(c_size_t) :: cell_count = 0
        type(c_ptr) :: cells = c_null_ptr
        type(c_ptr) :: cell_types = c_null_ptr
        integer(c_int) :: scalar_on_cells = 0
        integer(c_size_t) :: face_count = 0
        type(c_ptr) :: face_offsets = c_null_ptr, face_points = c_null_ptr
        type(c_ptr) :: owner = c_null_ptr, neighbour = c_null_ptr
        integer(c_size_t) :: internal_face_count = 0
        integer(c_size_t) :: triangle_count = 0
        type(c_ptr) :: triangles = c_null_ptr
        real(c_float) :: color(4) = 0
    end type

    type, bind(C) :: dvr_scene_desc
        type(c_ptr) :: grids = c_null_ptr          ! c_loc of a type(dvr_grid), target :: g(n)
        integer(c_size_t) :: grid_count = 0
        type(dvr_allocator) :: allocator
        integer(c_int) :: kdtree_leaf_size = 0
        integer(c_int) :: no_models = 0
        integer(c_int) :: hierarchy = DVR_HIERARCHY_ON_DEMAND
        integer(c_int) :: thread_count = 0
    end type

    type, bind(C) :: dvr_scene_info
        real(c_double) :: bounds(6) = 0, scalar_range(2) = 0
        integer(c_int64_t) :: vertex_count = 0, cell_count = 0, hole_cell_count = 0
        integer(c_int64_t) :: invalid_cell_count = 0, polygon_count = 0
        integer(c_int64_t) :: kdtree_nodes = 0, kdtree_polygons = 0
        integer(c_size_t) :: kdtree_bytes = 0, models_bytes = 0
        real(c_double) :: model_error_max = 0, seconds_kdtree = 0, seconds_models = 0
        integer(c_size_t) :: bytes = 0
    end type

    type, bind(C) :: dvr_node_info
        integer(c_size_t) :: index = 0
        integer(c_int) :: depth = 0
        real(c_double) :: region(6) = 0
        integer(c_int64_t) :: polygons = 0
        integer(c_int) :: is_leaf = 0, has_model = 0
        real(c_float) :: corner(8) = 0
        real(c_double) :: error = 0, data_min = 0, data_max = 0
    end type

    type, bind(C) :: dvr_view
        real(c_double) :: rotate(3) = 0
        real(c_double) :: scale = 0
        real(c_double) :: translate(3) = 0
        real(c_double) :: eye_distance = 0
        integer(c_int) :: projection = DVR_PROJECTION_PERSPECTIVE
        integer(c_int) :: transform = DVR_TRANSFORM_STABLE
        integer(c_int) :: has_restrict_box = 0
        real(c_double) :: restrict_box(6) = 0
        integer(c_int) :: has_view_box = 0
        real(c_double) :: view_box(6) = 0
    end type

    type, bind(C) :: dvr_tf_point
        real(c_double) :: value = 0, r = 0, g = 0, b = 0, tau = 0
    end type

    type, bind(C) :: dvr_transfer_function
        type(c_ptr) :: points = c_null_ptr         ! c_loc of a type(dvr_tf_point), target :: p(n)
        integer(c_size_t) :: point_count = 0
    end type

    type, bind(C) :: dvr_image
        integer(c_int) :: width = 0, height = 0
        type(c_ptr) :: rgba = c_null_ptr           ! c_loc of real(c_float), target :: rgba(4, w, h)
    end type

    type, bind(C) :: dvr_render_desc
        type(dvr_view) :: view
        type(dvr_transfer_function) :: tf
        integer(c_int) :: segment_rule = DVR_SEGMENT_RULE_DEFAULT
        integer(c_int) :: no_culling = 0
        real(c_double) :: transparency_epsilon = 0
        integer(c_int) :: thread_count = 0
        type(c_funptr) :: progress = c_null_funptr
        type(c_ptr) :: progress_user = c_null_ptr
        integer(c_int) :: preview = DVR_PREVIEW_OFF
        real(c_double) :: preview_error = 0
        integer(c_int) :: preview_box_pixels = 0
        integer(c_int) :: preview_measure = DVR_PREVIEW_SCALAR
    end type

    type, bind(C) :: dvr_render_stats
        integer(c_int) :: width = 0, height = 0
        integer(c_int64_t) :: polygons_total = 0, polygons_in_ybuckets = 0
        integer(c_int64_t) :: polygons_behind_eye = 0, fragments = 0, segments = 0
        integer(c_int64_t) :: pixels_terminated = 0
        real(c_double) :: seconds_transform = 0, seconds_ybuckets = 0
        real(c_double) :: seconds_scanlines = 0, seconds_total = 0
        real(c_double) :: seconds_hierarchy = 0
        integer(c_size_t) :: peak_bytes = 0, bytes_vertices = 0, bytes_ybuckets = 0
        integer(c_size_t) :: bytes_scanlines = 0
        integer(c_int) :: threads = 0
        integer(c_int64_t) :: nodes_modelled = 0, model_boxes = 0, model_lookups = 0
    end type

    interface
        function dvr_result_string(r) bind(C, name="dvr_result_string")
            import :: c_int, c_ptr
            integer(c_int), value :: r
            type(c_ptr) :: dvr_result_string
        end function

        function dvr_scene_create(desc, scene, err) bind(C, name="dvr_scene_create")
            import :: c_int, c_ptr, dvr_scene_desc, dvr_error
            type(dvr_scene_desc), intent(in) :: desc
            type(c_ptr), intent(out) :: scene
            type(dvr_error), intent(inout) :: err
            integer(c_int) :: dvr_scene_create
        end function

        subroutine dvr_scene_destroy(scene) bind(C, name="dvr_scene_destroy")
            import :: c_ptr
            type(c_ptr), value :: scene
        end subroutine

        subroutine dvr_scene_get_info(scene, info) bind(C, name="dvr_scene_get_info")
            import :: c_ptr, dvr_scene_info
            type(c_ptr), value :: scene
            type(dvr_scene_info), intent(out) :: info
        end subroutine

        function dvr_scene_build_hierarchy(scene, err) bind(C, name="dvr_scene_build_hierarchy")
            import :: c_int, c_ptr, dvr_error
            type(c_ptr), value :: scene
            type(dvr_error), intent(inout) :: err
            integer(c_int) :: dvr_scene_build_hierarchy
        end function

        ! scalar: c_loc of the new array, or c_null_ptr for the same array with new contents
        function dvr_scene_update_scalars(scene, grid, scalar, err) &
                bind(C, name="dvr_scene_update_scalars")
            import :: c_int, c_ptr, c_size_t, dvr_error
            type(c_ptr), value :: scene
            integer(c_size_t), value :: grid
            type(c_ptr), value :: scalar
            type(dvr_error), intent(inout) :: err
            integer(c_int) :: dvr_scene_update_scalars
        end function

        function dvr_scene_update_points(scene, grid, x, y, z, err) &
                bind(C, name="dvr_scene_update_points")
            import :: c_int, c_ptr, c_size_t, dvr_error
            type(c_ptr), value :: scene
            integer(c_size_t), value :: grid
            type(c_ptr), value :: x, y, z
            type(dvr_error), intent(inout) :: err
            integer(c_int) :: dvr_scene_update_points
        end function

        ! fn: c_funloc of an integer(c_int) function (node, user) bind(C) with
        ! type(dvr_node_info), intent(in) :: node and type(c_ptr), value :: user
        subroutine dvr_scene_visit_nodes(scene, fn, user) bind(C, name="dvr_scene_visit_nodes")
            import :: c_ptr, c_funptr
            type(c_ptr), value :: scene
            type(c_funptr), value :: fn
            type(c_ptr), value :: user
        end subroutine

        subroutine dvr_tf_default(scene, points) bind(C, name="dvr_tf_default")
            import :: c_ptr, dvr_tf_point, DVR_TF_DEFAULT_POINT_COUNT
            type(c_ptr), value :: scene
            type(dvr_tf_point), intent(out) :: points(DVR_TF_DEFAULT_POINT_COUNT)
        end subroutine

        function dvr_tf_colormap(name, lo, hi, tau_lo, tau_hi, points, count, err) &
                bind(C, name="dvr_tf_colormap")
            import :: c_int, c_char, c_double, c_size_t, dvr_tf_point, dvr_error, &
                DVR_TF_COLORMAP_MAX_POINTS
            character(kind=c_char), intent(in) :: name(*)
            real(c_double), value :: lo, hi, tau_lo, tau_hi
            type(dvr_tf_point), intent(out) :: points(DVR_TF_COLORMAP_MAX_POINTS)
            integer(c_size_t), intent(out) :: count
            type(dvr_error), intent(inout) :: err
            integer(c_int) :: dvr_tf_colormap
        end function

        function dvr_tf_parse(text, length, points, capacity, count, err) &
                bind(C, name="dvr_tf_parse")
            import :: c_int, c_char, c_size_t, dvr_tf_point, dvr_error
            character(kind=c_char), intent(in) :: text(*)
            integer(c_size_t), value :: length
            type(dvr_tf_point), intent(inout) :: points(*)
            integer(c_size_t), value :: capacity
            integer(c_size_t), intent(out) :: count
            type(dvr_error), intent(inout) :: err
            integer(c_int) :: dvr_tf_parse
        end function

        ! end: c_null_ptr, or c_loc of a type(c_ptr) that receives where the number ends
        function dvr_parse_number(s, end) bind(C, name="dvr_parse_number")
            import :: c_char, c_double, c_ptr
            character(kind=c_char), intent(in) :: s(*)
            type(c_ptr), value :: end
            real(c_double) :: dvr_parse_number
        end function

        ! out: width*height*4 bytes, rows top to bottom
        subroutine dvr_image_to_rgba8(image, background, out) bind(C, name="dvr_image_to_rgba8")
            import :: c_float, c_signed_char, dvr_image
            type(dvr_image), intent(in) :: image
            real(c_float), intent(in) :: background(3)
            integer(c_signed_char), intent(out) :: out(*)
        end subroutine

        function dvr_image_write_png(image, background, path, err) &
                bind(C, name="dvr_image_write_png")
            import :: c_int, c_char, c_float, dvr_image, dvr_error
            type(dvr_image), intent(in) :: image
            real(c_float), intent(in) :: background(3)
            character(kind=c_char), intent(in) :: path(*)
            type(dvr_error), intent(inout) :: err
            integer(c_int) :: dvr_image_write_png
        end function

        ! stats: c_null_ptr or c_loc of a type(dvr_render_stats), target
        function dvr_render(scene, desc, image, stats, err) bind(C, name="dvr_render")
            import :: c_int, c_ptr, dvr_render_desc, dvr_image, dvr_error
            type(c_ptr), value :: scene
            type(dvr_render_desc), intent(in) :: desc
            type(dvr_image), intent(inout) :: image
            type(c_ptr), value :: stats
            type(dvr_error), intent(inout) :: err
            integer(c_int) :: dvr_render
        end function

        function dvr_render_desc_resolve(scene, desc, out, err) &
                bind(C, name="dvr_render_desc_resolve")
            import :: c_int, c_ptr, dvr_render_desc, dvr_error
            type(c_ptr), value :: scene
            type(dvr_render_desc), intent(in) :: desc
            type(dvr_render_desc), intent(out) :: out
            type(dvr_error), intent(inout) :: err
            integer(c_int) :: dvr_render_desc_resolve
        end function
    end interface

contains

    ! The message of err as a Fortran string (without the terminating NUL).
    function dvr_error_message(err) result(s)
        type(dvr_error), intent(in) :: err
        character(len=:), allocatable :: s
        integer :: n
        n = 0
        do while (n < size(err%message))
            if (err%message(n + 1) == c_null_char) exit
            n = n + 1
        end do
        allocate(character(len=n) :: s)
        s = transfer(err%message(1:n), s)
    end function

    ! dvr_result_string(code) as a Fortran string.
    function dvr_result_name(code) result(s)
        integer(c_int), intent(in) :: code
        character(len=:), allocatable :: s
        character(kind=c_char), pointer :: p(:)
        integer :: n
        call c_f_pointer(dvr_result_string(code), p, [256])
        n = 0
        do while (n < 256)
            if (p(n + 1) == c_null_char) exit
            n = n + 1
        end do
        allocate(character(len=n) :: s)
        s = transfer(p(1:n), s)
    end function

    ! dvr_tf_colormap with a Fortran string for the name.
    function dvr_tf_colormap_f(name, lo, hi, tau_lo, tau_hi, points, count, err) result(r)
        character(len=*), intent(in) :: name
        real(c_double), intent(in) :: lo, hi, tau_lo, tau_hi
        type(dvr_tf_point), intent(out) :: points(DVR_TF_COLORMAP_MAX_POINTS)
        integer(c_size_t), intent(out) :: count
        type(dvr_error), intent(inout) :: err
        integer(c_int) :: r
        r = dvr_tf_colormap(to_c(name), lo, hi, tau_lo, tau_hi, points, count, err)
    end function

    ! dvr_image_write_png with a Fortran string for the path.
    function dvr_image_write_png_f(image, background, path, err) result(r)
        type(dvr_image), intent(in) :: image
        real(c_float), intent(in) :: background(3)
        character(len=*), intent(in) :: path
        type(dvr_error), intent(inout) :: err
        integer(c_int) :: r
        r = dvr_image_write_png(image, background, to_c(path), err)
    end function

    ! s as a NUL-terminated C string.
    function to_c(s) result(c)
        character(len=*), intent(in) :: s
        character(kind=c_char) :: c(len(s) + 1)
        integer :: i
        do i = 1, len(s)
            c(i) = s(i:i)
        end do
        c(len(s) + 1) = c_null_char
    end function
end module dvr
