! layout.f90: the sizes and field offsets of the Fortran module's types (see layout.c).
! Written by make_layout.py.
program layout
    use dvr
    implicit none
    type(dvr_error), target :: v_dvr_error
    type(dvr_allocator), target :: v_dvr_allocator
    type(dvr_grid), target :: v_dvr_grid
    type(dvr_scene_desc), target :: v_dvr_scene_desc
    type(dvr_scene_info), target :: v_dvr_scene_info
    type(dvr_node_info), target :: v_dvr_node_info
    type(dvr_view), target :: v_dvr_view
    type(dvr_tf_point), target :: v_dvr_tf_point
    type(dvr_transfer_function), target :: v_dvr_transfer_function
    type(dvr_image), target :: v_dvr_image
    type(dvr_render_desc), target :: v_dvr_render_desc
    type(dvr_render_stats), target :: v_dvr_render_stats
    integer(c_intptr_t) :: b
    print "(a, i0)", "dvr_error size ", c_sizeof(v_dvr_error)
    b = transfer(c_loc(v_dvr_error), b)
    print "(a, i0, a, i0)", "dvr_error code ", &
        transfer(c_loc(v_dvr_error%code), b) - b, " ", c_sizeof(v_dvr_error%code)
    print "(a, i0, a, i0)", "dvr_error message ", &
        transfer(c_loc(v_dvr_error%message), b) - b, " ", c_sizeof(v_dvr_error%message)
    print "(a, i0)", "dvr_allocator size ", c_sizeof(v_dvr_allocator)
    b = transfer(c_loc(v_dvr_allocator), b)
    print "(a, i0, a, i0)", "dvr_allocator alloc ", &
        transfer(c_loc(v_dvr_allocator%alloc), b) - b, " ", c_sizeof(v_dvr_allocator%alloc)
    print "(a, i0, a, i0)", "dvr_allocator free ", &
        transfer(c_loc(v_dvr_allocator%free), b) - b, " ", c_sizeof(v_dvr_allocator%free)
    print "(a, i0, a, i0)", "dvr_allocator user ", &
        transfer(c_loc(v_dvr_allocator%user), b) - b, " ", c_sizeof(v_dvr_allocator%user)
    print "(a, i0)", "dvr_grid size ", c_sizeof(v_dvr_grid)
    b = transfer(c_loc(v_dvr_grid), b)
    print "(a, i0, a, i0)", "dvr_grid kind ", &
        transfer(c_loc(v_dvr_grid%kind), b) - b, " ", c_sizeof(v_dvr_grid%kind)
    print "(a, i0, a, i0)", "dvr_grid type ", &
        transfer(c_loc(v_dvr_grid%type), b) - b, " ", c_sizeof(v_dvr_grid%type)
    print "(a, i0, a, i0)", "dvr_grid ni ", &
        transfer(c_loc(v_dvr_grid%ni), b) - b, " ", c_sizeof(v_dvr_grid%ni)
    print "(a, i0, a, i0)", "dvr_grid nj ", &
        transfer(c_loc(v_dvr_grid%nj), b) - b, " ", c_sizeof(v_dvr_grid%nj)
    print "(a, i0, a, i0)", "dvr_grid nk ", &
        transfer(c_loc(v_dvr_grid%nk), b) - b, " ", c_sizeof(v_dvr_grid%nk)
    print "(a, i0, a, i0)", "dvr_grid x ", &
        transfer(c_loc(v_dvr_grid%x), b) - b, " ", c_sizeof(v_dvr_grid%x)
    print "(a, i0, a, i0)", "dvr_grid y ", &
        transfer(c_loc(v_dvr_grid%y), b) - b, " ", c_sizeof(v_dvr_grid%y)
    print "(a, i0, a, i0)", "dvr_grid z ", &
        transfer(c_loc(v_dvr_grid%z), b) - b, " ", c_sizeof(v_dvr_grid%z)
    print "(a, i0, a, i0)", "dvr_grid scalar ", &
        transfer(c_loc(v_dvr_grid%scalar), b) - b, " ", c_sizeof(v_dvr_grid%scalar)
    print "(a, i0, a, i0)", "dvr_grid iblank ", &
        transfer(c_loc(v_dvr_grid%iblank), b) - b, " ", c_sizeof(v_dvr_grid%iblank)
    print "(a, i0, a, i0)", "dvr_grid array_dims ", &
        transfer(c_loc(v_dvr_grid%array_dims), b) - b, " ", c_sizeof(v_dvr_grid%array_dims)
    print "(a, i0, a, i0)", "dvr_grid array_first ", &
        transfer(c_loc(v_dvr_grid%array_first), b) - b, " ", c_sizeof(v_dvr_grid%array_first)
    print "(a, i0, a, i0)", "dvr_grid point_count ", &
        transfer(c_loc(v_dvr_grid%point_count), b) - b, " ", c_sizeof(v_dvr_grid%point_count)
    print "(a, i0, a, i0)", "dvr_grid index_type ", &
        transfer(c_loc(v_dvr_grid%index_type), b) - b, " ", c_sizeof(v_dvr_grid%index_type)
    print "(a, i0, a, i0)", "dvr_grid cell_count ", &
        transfer(c_loc(v_dvr_grid%cell_count), b) - b, " ", c_sizeof(v_dvr_grid%cell_count)
    print "(a, i0, a, i0)", "dvr_grid cells ", &
        transfer(c_loc(v_dvr_grid%cells), b) - b, " ", c_sizeof(v_dvr_grid%cells)
    print "(a, i0, a, i0)", "dvr_grid cell_types ", &
        transfer(c_loc(v_dvr_grid%cell_types), b) - b, " ", c_sizeof(v_dvr_grid%cell_types)
    print "(a, i0, a, i0)", "dvr_grid scalar_on_cells ", &
        transfer(c_loc(v_dvr_grid%scalar_on_cells), b) - b, " ", c_sizeof(v_dvr_grid%scalar_on_cells)
    print "(a, i0, a, i0)", "dvr_grid face_count ", &
        transfer(c_loc(v_dvr_grid%face_count), b) - b, " ", c_sizeof(v_dvr_grid%face_count)
    print "(a, i0, a, i0)", "dvr_grid face_offsets ", &
        transfer(c_loc(v_dvr_grid%face_offsets), b) - b, " ", c_sizeof(v_dvr_grid%face_offsets)
    print "(a, i0, a, i0)", "dvr_grid face_points ", &
        transfer(c_loc(v_dvr_grid%face_points), b) - b, " ", c_sizeof(v_dvr_grid%face_points)
    print "(a, i0, a, i0)", "dvr_grid owner ", &
        transfer(c_loc(v_dvr_grid%owner), b) - b, " ", c_sizeof(v_dvr_grid%owner)
    print "(a, i0, a, i0)", "dvr_grid neighbour ", &
        transfer(c_loc(v_dvr_grid%neighbour), b) - b, " ", c_sizeof(v_dvr_grid%neighbour)
    print "(a, i0, a, i0)", "dvr_grid internal_face_count ", &
        transfer(c_loc(v_dvr_grid%internal_face_count), b) - b, " ", c_sizeof(v_dvr_grid%internal_face_count)
    print "(a, i0, a, i0)", "dvr_grid triangle_count ", &
        transfer(c_loc(v_dvr_grid%triangle_count), b) - b, " ", c_sizeof(v_dvr_grid%triangle_count)
    print "(a, i0, a, i0)", "dvr_grid triangles ", &
        transfer(c_loc(v_dvr_grid%triangles), b) - b, " ", c_sizeof(v_dvr_grid%triangles)
    print "(a, i0, a, i0)", "dvr_grid color ", &
        transfer(c_loc(v_dvr_grid%color), b) - b, " ", c_sizeof(v_dvr_grid%color)
    print "(a, i0)", "dvr_scene_desc size ", c_sizeof(v_dvr_scene_desc)
    b = transfer(c_loc(v_dvr_scene_desc), b)
    print "(a, i0, a, i0)", "dvr_scene_desc grids ", &
        transfer(c_loc(v_dvr_scene_desc%grids), b) - b, " ", c_sizeof(v_dvr_scene_desc%grids)
    print "(a, i0, a, i0)", "dvr_scene_desc grid_count ", &
        transfer(c_loc(v_dvr_scene_desc%grid_count), b) - b, " ", c_sizeof(v_dvr_scene_desc%grid_count)
    print "(a, i0, a, i0)", "dvr_scene_desc allocator ", &
        transfer(c_loc(v_dvr_scene_desc%allocator), b) - b, " ", c_sizeof(v_dvr_scene_desc%allocator)
    print "(a, i0, a, i0)", "dvr_scene_desc kdtree_leaf_size ", &
        transfer(c_loc(v_dvr_scene_desc%kdtree_leaf_size), b) - b, " ", c_sizeof(v_dvr_scene_desc%kdtree_leaf_size)
    print "(a, i0, a, i0)", "dvr_scene_desc no_models ", &
        transfer(c_loc(v_dvr_scene_desc%no_models), b) - b, " ", c_sizeof(v_dvr_scene_desc%no_models)
    print "(a, i0, a, i0)", "dvr_scene_desc hierarchy ", &
        transfer(c_loc(v_dvr_scene_desc%hierarchy), b) - b, " ", c_sizeof(v_dvr_scene_desc%hierarchy)
    print "(a, i0, a, i0)", "dvr_scene_desc thread_count ", &
        transfer(c_loc(v_dvr_scene_desc%thread_count), b) - b, " ", c_sizeof(v_dvr_scene_desc%thread_count)
    print "(a, i0)", "dvr_scene_info size ", c_sizeof(v_dvr_scene_info)
    b = transfer(c_loc(v_dvr_scene_info), b)
    print "(a, i0, a, i0)", "dvr_scene_info bounds ", &
        transfer(c_loc(v_dvr_scene_info%bounds), b) - b, " ", c_sizeof(v_dvr_scene_info%bounds)
    print "(a, i0, a, i0)", "dvr_scene_info scalar_range ", &
        transfer(c_loc(v_dvr_scene_info%scalar_range), b) - b, " ", c_sizeof(v_dvr_scene_info%scalar_range)
    print "(a, i0, a, i0)", "dvr_scene_info vertex_count ", &
        transfer(c_loc(v_dvr_scene_info%vertex_count), b) - b, " ", c_sizeof(v_dvr_scene_info%vertex_count)
    print "(a, i0, a, i0)", "dvr_scene_info cell_count ", &
        transfer(c_loc(v_dvr_scene_info%cell_count), b) - b, " ", c_sizeof(v_dvr_scene_info%cell_count)
    print "(a, i0, a, i0)", "dvr_scene_info hole_cell_count ", &
        transfer(c_loc(v_dvr_scene_info%hole_cell_count), b) - b, " ", c_sizeof(v_dvr_scene_info%hole_cell_count)
    print "(a, i0, a, i0)", "dvr_scene_info invalid_cell_count ", &
        transfer(c_loc(v_dvr_scene_info%invalid_cell_count), b) - b, " ", c_sizeof(v_dvr_scene_info%invalid_cell_count)
    print "(a, i0, a, i0)", "dvr_scene_info polygon_count ", &
        transfer(c_loc(v_dvr_scene_info%polygon_count), b) - b, " ", c_sizeof(v_dvr_scene_info%polygon_count)
    print "(a, i0, a, i0)", "dvr_scene_info kdtree_nodes ", &
        transfer(c_loc(v_dvr_scene_info%kdtree_nodes), b) - b, " ", c_sizeof(v_dvr_scene_info%kdtree_nodes)
    print "(a, i0, a, i0)", "dvr_scene_info kdtree_polygons ", &
        transfer(c_loc(v_dvr_scene_info%kdtree_polygons), b) - b, " ", c_sizeof(v_dvr_scene_info%kdtree_polygons)
    print "(a, i0, a, i0)", "dvr_scene_info kdtree_bytes ", &
        transfer(c_loc(v_dvr_scene_info%kdtree_bytes), b) - b, " ", c_sizeof(v_dvr_scene_info%kdtree_bytes)
    print "(a, i0, a, i0)", "dvr_scene_info models_bytes ", &
        transfer(c_loc(v_dvr_scene_info%models_bytes), b) - b, " ", c_sizeof(v_dvr_scene_info%models_bytes)
    print "(a, i0, a, i0)", "dvr_scene_info model_error_max ", &
        transfer(c_loc(v_dvr_scene_info%model_error_max), b) - b, " ", c_sizeof(v_dvr_scene_info%model_error_max)
    print "(a, i0, a, i0)", "dvr_scene_info seconds_kdtree ", &
        transfer(c_loc(v_dvr_scene_info%seconds_kdtree), b) - b, " ", c_sizeof(v_dvr_scene_info%seconds_kdtree)
    print "(a, i0, a, i0)", "dvr_scene_info seconds_models ", &
        transfer(c_loc(v_dvr_scene_info%seconds_models), b) - b, " ", c_sizeof(v_dvr_scene_info%seconds_models)
    print "(a, i0, a, i0)", "dvr_scene_info bytes ", &
        transfer(c_loc(v_dvr_scene_info%bytes), b) - b, " ", c_sizeof(v_dvr_scene_info%bytes)
    print "(a, i0)", "dvr_node_info size ", c_sizeof(v_dvr_node_info)
    b = transfer(c_loc(v_dvr_node_info), b)
    print "(a, i0, a, i0)", "dvr_node_info index ", &
        transfer(c_loc(v_dvr_node_info%index), b) - b, " ", c_sizeof(v_dvr_node_info%index)
    print "(a, i0, a, i0)", "dvr_node_info depth ", &
        transfer(c_loc(v_dvr_node_info%depth), b) - b, " ", c_sizeof(v_dvr_node_info%depth)
    print "(a, i0, a, i0)", "dvr_node_info region ", &
        transfer(c_loc(v_dvr_node_info%region), b) - b, " ", c_sizeof(v_dvr_node_info%region)
    print "(a, i0, a, i0)", "dvr_node_info polygons ", &
        transfer(c_loc(v_dvr_node_info%polygons), b) - b, " ", c_sizeof(v_dvr_node_info%polygons)
    print "(a, i0, a, i0)", "dvr_node_info is_leaf ", &
        transfer(c_loc(v_dvr_node_info%is_leaf), b) - b, " ", c_sizeof(v_dvr_node_info%is_leaf)
    print "(a, i0, a, i0)", "dvr_node_info has_model ", &
        transfer(c_loc(v_dvr_node_info%has_model), b) - b, " ", c_sizeof(v_dvr_node_info%has_model)
    print "(a, i0, a, i0)", "dvr_node_info corner ", &
        transfer(c_loc(v_dvr_node_info%corner), b) - b, " ", c_sizeof(v_dvr_node_info%corner)
    print "(a, i0, a, i0)", "dvr_node_info error ", &
        transfer(c_loc(v_dvr_node_info%error), b) - b, " ", c_sizeof(v_dvr_node_info%error)
    print "(a, i0, a, i0)", "dvr_node_info data_min ", &
        transfer(c_loc(v_dvr_node_info%data_min), b) - b, " ", c_sizeof(v_dvr_node_info%data_min)
    print "(a, i0, a, i0)", "dvr_node_info data_max ", &
        transfer(c_loc(v_dvr_node_info%data_max), b) - b, " ", c_sizeof(v_dvr_node_info%data_max)
    print "(a, i0)", "dvr_view size ", c_sizeof(v_dvr_view)
    b = transfer(c_loc(v_dvr_view), b)
    print "(a, i0, a, i0)", "dvr_view rotate ", &
        transfer(c_loc(v_dvr_view%rotate), b) - b, " ", c_sizeof(v_dvr_view%rotate)
    print "(a, i0, a, i0)", "dvr_view scale ", &
        transfer(c_loc(v_dvr_view%scale), b) - b, " ", c_sizeof(v_dvr_view%scale)
    print "(a, i0, a, i0)", "dvr_view translate ", &
        transfer(c_loc(v_dvr_view%translate), b) - b, " ", c_sizeof(v_dvr_view%translate)
    print "(a, i0, a, i0)", "dvr_view eye_distance ", &
        transfer(c_loc(v_dvr_view%eye_distance), b) - b, " ", c_sizeof(v_dvr_view%eye_distance)
    print "(a, i0, a, i0)", "dvr_view projection ", &
        transfer(c_loc(v_dvr_view%projection), b) - b, " ", c_sizeof(v_dvr_view%projection)
    print "(a, i0, a, i0)", "dvr_view transform ", &
        transfer(c_loc(v_dvr_view%transform), b) - b, " ", c_sizeof(v_dvr_view%transform)
    print "(a, i0, a, i0)", "dvr_view has_restrict_box ", &
        transfer(c_loc(v_dvr_view%has_restrict_box), b) - b, " ", c_sizeof(v_dvr_view%has_restrict_box)
    print "(a, i0, a, i0)", "dvr_view restrict_box ", &
        transfer(c_loc(v_dvr_view%restrict_box), b) - b, " ", c_sizeof(v_dvr_view%restrict_box)
    print "(a, i0, a, i0)", "dvr_view has_view_box ", &
        transfer(c_loc(v_dvr_view%has_view_box), b) - b, " ", c_sizeof(v_dvr_view%has_view_box)
    print "(a, i0, a, i0)", "dvr_view view_box ", &
        transfer(c_loc(v_dvr_view%view_box), b) - b, " ", c_sizeof(v_dvr_view%view_box)
    print "(a, i0)", "dvr_tf_point size ", c_sizeof(v_dvr_tf_point)
    b = transfer(c_loc(v_dvr_tf_point), b)
    print "(a, i0, a, i0)", "dvr_tf_point value ", &
        transfer(c_loc(v_dvr_tf_point%value), b) - b, " ", c_sizeof(v_dvr_tf_point%value)
    print "(a, i0, a, i0)", "dvr_tf_point r ", &
        transfer(c_loc(v_dvr_tf_point%r), b) - b, " ", c_sizeof(v_dvr_tf_point%r)
    print "(a, i0, a, i0)", "dvr_tf_point g ", &
        transfer(c_loc(v_dvr_tf_point%g), b) - b, " ", c_sizeof(v_dvr_tf_point%g)
    print "(a, i0, a, i0)", "dvr_tf_point b ", &
        transfer(c_loc(v_dvr_tf_point%b), b) - b, " ", c_sizeof(v_dvr_tf_point%b)
    print "(a, i0, a, i0)", "dvr_tf_point tau ", &
        transfer(c_loc(v_dvr_tf_point%tau), b) - b, " ", c_sizeof(v_dvr_tf_point%tau)
    print "(a, i0)", "dvr_transfer_function size ", c_sizeof(v_dvr_transfer_function)
    b = transfer(c_loc(v_dvr_transfer_function), b)
    print "(a, i0, a, i0)", "dvr_transfer_function points ", &
        transfer(c_loc(v_dvr_transfer_function%points), b) - b, " ", c_sizeof(v_dvr_transfer_function%points)
    print "(a, i0, a, i0)", "dvr_transfer_function point_count ", &
        transfer(c_loc(v_dvr_transfer_function%point_count), b) - b, " ", c_sizeof(v_dvr_transfer_function%point_count)
    print "(a, i0)", "dvr_image size ", c_sizeof(v_dvr_image)
    b = transfer(c_loc(v_dvr_image), b)
    print "(a, i0, a, i0)", "dvr_image width ", &
        transfer(c_loc(v_dvr_image%width), b) - b, " ", c_sizeof(v_dvr_image%width)
    print "(a, i0, a, i0)", "dvr_image height ", &
        transfer(c_loc(v_dvr_image%height), b) - b, " ", c_sizeof(v_dvr_image%height)
    print "(a, i0, a, i0)", "dvr_image rgba ", &
        transfer(c_loc(v_dvr_image%rgba), b) - b, " ", c_sizeof(v_dvr_image%rgba)
    print "(a, i0)", "dvr_render_desc size ", c_sizeof(v_dvr_render_desc)
    b = transfer(c_loc(v_dvr_render_desc), b)
    print "(a, i0, a, i0)", "dvr_render_desc view ", &
        transfer(c_loc(v_dvr_render_desc%view), b) - b, " ", c_sizeof(v_dvr_render_desc%view)
    print "(a, i0, a, i0)", "dvr_render_desc tf ", &
        transfer(c_loc(v_dvr_render_desc%tf), b) - b, " ", c_sizeof(v_dvr_render_desc%tf)
    print "(a, i0, a, i0)", "dvr_render_desc segment_rule ", &
        transfer(c_loc(v_dvr_render_desc%segment_rule), b) - b, " ", c_sizeof(v_dvr_render_desc%segment_rule)
    print "(a, i0, a, i0)", "dvr_render_desc no_culling ", &
        transfer(c_loc(v_dvr_render_desc%no_culling), b) - b, " ", c_sizeof(v_dvr_render_desc%no_culling)
    print "(a, i0, a, i0)", "dvr_render_desc transparency_epsilon ", &
        transfer(c_loc(v_dvr_render_desc%transparency_epsilon), b) - b, " ", c_sizeof(v_dvr_render_desc%transparency_epsilon)
    print "(a, i0, a, i0)", "dvr_render_desc thread_count ", &
        transfer(c_loc(v_dvr_render_desc%thread_count), b) - b, " ", c_sizeof(v_dvr_render_desc%thread_count)
    print "(a, i0, a, i0)", "dvr_render_desc progress ", &
        transfer(c_loc(v_dvr_render_desc%progress), b) - b, " ", c_sizeof(v_dvr_render_desc%progress)
    print "(a, i0, a, i0)", "dvr_render_desc progress_user ", &
        transfer(c_loc(v_dvr_render_desc%progress_user), b) - b, " ", c_sizeof(v_dvr_render_desc%progress_user)
    print "(a, i0, a, i0)", "dvr_render_desc preview ", &
        transfer(c_loc(v_dvr_render_desc%preview), b) - b, " ", c_sizeof(v_dvr_render_desc%preview)
    print "(a, i0, a, i0)", "dvr_render_desc preview_error ", &
        transfer(c_loc(v_dvr_render_desc%preview_error), b) - b, " ", c_sizeof(v_dvr_render_desc%preview_error)
    print "(a, i0, a, i0)", "dvr_render_desc preview_box_pixels ", &
        transfer(c_loc(v_dvr_render_desc%preview_box_pixels), b) - b, " ", c_sizeof(v_dvr_render_desc%preview_box_pixels)
    print "(a, i0, a, i0)", "dvr_render_desc preview_measure ", &
        transfer(c_loc(v_dvr_render_desc%preview_measure), b) - b, " ", c_sizeof(v_dvr_render_desc%preview_measure)
    print "(a, i0)", "dvr_render_stats size ", c_sizeof(v_dvr_render_stats)
    b = transfer(c_loc(v_dvr_render_stats), b)
    print "(a, i0, a, i0)", "dvr_render_stats width ", &
        transfer(c_loc(v_dvr_render_stats%width), b) - b, " ", c_sizeof(v_dvr_render_stats%width)
    print "(a, i0, a, i0)", "dvr_render_stats height ", &
        transfer(c_loc(v_dvr_render_stats%height), b) - b, " ", c_sizeof(v_dvr_render_stats%height)
    print "(a, i0, a, i0)", "dvr_render_stats polygons_total ", &
        transfer(c_loc(v_dvr_render_stats%polygons_total), b) - b, " ", c_sizeof(v_dvr_render_stats%polygons_total)
    print "(a, i0, a, i0)", "dvr_render_stats polygons_in_ybuckets ", &
        transfer(c_loc(v_dvr_render_stats%polygons_in_ybuckets), b) - b, " ", c_sizeof(v_dvr_render_stats%polygons_in_ybuckets)
    print "(a, i0, a, i0)", "dvr_render_stats polygons_behind_eye ", &
        transfer(c_loc(v_dvr_render_stats%polygons_behind_eye), b) - b, " ", c_sizeof(v_dvr_render_stats%polygons_behind_eye)
    print "(a, i0, a, i0)", "dvr_render_stats fragments ", &
        transfer(c_loc(v_dvr_render_stats%fragments), b) - b, " ", c_sizeof(v_dvr_render_stats%fragments)
    print "(a, i0, a, i0)", "dvr_render_stats segments ", &
        transfer(c_loc(v_dvr_render_stats%segments), b) - b, " ", c_sizeof(v_dvr_render_stats%segments)
    print "(a, i0, a, i0)", "dvr_render_stats pixels_terminated ", &
        transfer(c_loc(v_dvr_render_stats%pixels_terminated), b) - b, " ", c_sizeof(v_dvr_render_stats%pixels_terminated)
    print "(a, i0, a, i0)", "dvr_render_stats seconds_transform ", &
        transfer(c_loc(v_dvr_render_stats%seconds_transform), b) - b, " ", c_sizeof(v_dvr_render_stats%seconds_transform)
    print "(a, i0, a, i0)", "dvr_render_stats seconds_ybuckets ", &
        transfer(c_loc(v_dvr_render_stats%seconds_ybuckets), b) - b, " ", c_sizeof(v_dvr_render_stats%seconds_ybuckets)
    print "(a, i0, a, i0)", "dvr_render_stats seconds_scanlines ", &
        transfer(c_loc(v_dvr_render_stats%seconds_scanlines), b) - b, " ", c_sizeof(v_dvr_render_stats%seconds_scanlines)
    print "(a, i0, a, i0)", "dvr_render_stats seconds_total ", &
        transfer(c_loc(v_dvr_render_stats%seconds_total), b) - b, " ", c_sizeof(v_dvr_render_stats%seconds_total)
    print "(a, i0, a, i0)", "dvr_render_stats seconds_hierarchy ", &
        transfer(c_loc(v_dvr_render_stats%seconds_hierarchy), b) - b, " ", c_sizeof(v_dvr_render_stats%seconds_hierarchy)
    print "(a, i0, a, i0)", "dvr_render_stats peak_bytes ", &
        transfer(c_loc(v_dvr_render_stats%peak_bytes), b) - b, " ", c_sizeof(v_dvr_render_stats%peak_bytes)
    print "(a, i0, a, i0)", "dvr_render_stats bytes_vertices ", &
        transfer(c_loc(v_dvr_render_stats%bytes_vertices), b) - b, " ", c_sizeof(v_dvr_render_stats%bytes_vertices)
    print "(a, i0, a, i0)", "dvr_render_stats bytes_ybuckets ", &
        transfer(c_loc(v_dvr_render_stats%bytes_ybuckets), b) - b, " ", c_sizeof(v_dvr_render_stats%bytes_ybuckets)
    print "(a, i0, a, i0)", "dvr_render_stats bytes_scanlines ", &
        transfer(c_loc(v_dvr_render_stats%bytes_scanlines), b) - b, " ", c_sizeof(v_dvr_render_stats%bytes_scanlines)
    print "(a, i0, a, i0)", "dvr_render_stats threads ", &
        transfer(c_loc(v_dvr_render_stats%threads), b) - b, " ", c_sizeof(v_dvr_render_stats%threads)
    print "(a, i0, a, i0)", "dvr_render_stats nodes_modelled ", &
        transfer(c_loc(v_dvr_render_stats%nodes_modelled), b) - b, " ", c_sizeof(v_dvr_render_stats%nodes_modelled)
    print "(a, i0, a, i0)", "dvr_render_stats model_boxes ", &
        transfer(c_loc(v_dvr_render_stats%model_boxes), b) - b, " ", c_sizeof(v_dvr_render_stats%model_boxes)
    print "(a, i0, a, i0)", "dvr_render_stats model_lookups ", &
        transfer(c_loc(v_dvr_render_stats%model_lookups), b) - b, " ", c_sizeof(v_dvr_render_stats%model_lookups)
end program layout
