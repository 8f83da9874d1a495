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
    print "(a, i0)", "dvr_error code ", transfer(c_loc(v_dvr_error%code), b) - b
    print "(a, i0)", "dvr_error message ", transfer(c_loc(v_dvr_error%message), b) - b
    print "(a, i0)", "dvr_allocator size ", c_sizeof(v_dvr_allocator)
    b = transfer(c_loc(v_dvr_allocator), b)
    print "(a, i0)", "dvr_allocator alloc ", transfer(c_loc(v_dvr_allocator%alloc), b) - b
    print "(a, i0)", "dvr_allocator free ", transfer(c_loc(v_dvr_allocator%free), b) - b
    print "(a, i0)", "dvr_allocator user ", transfer(c_loc(v_dvr_allocator%user), b) - b
    print "(a, i0)", "dvr_grid size ", c_sizeof(v_dvr_grid)
    b = transfer(c_loc(v_dvr_grid), b)
    print "(a, i0)", "dvr_grid kind ", transfer(c_loc(v_dvr_grid%kind), b) - b
    print "(a, i0)", "dvr_grid type ", transfer(c_loc(v_dvr_grid%type), b) - b
    print "(a, i0)", "dvr_grid ni ", transfer(c_loc(v_dvr_grid%ni), b) - b
    print "(a, i0)", "dvr_grid nj ", transfer(c_loc(v_dvr_grid%nj), b) - b
    print "(a, i0)", "dvr_grid nk ", transfer(c_loc(v_dvr_grid%nk), b) - b
    print "(a, i0)", "dvr_grid x ", transfer(c_loc(v_dvr_grid%x), b) - b
    print "(a, i0)", "dvr_grid y ", transfer(c_loc(v_dvr_grid%y), b) - b
    print "(a, i0)", "dvr_grid z ", transfer(c_loc(v_dvr_grid%z), b) - b
    print "(a, i0)", "dvr_grid scalar ", transfer(c_loc(v_dvr_grid%scalar), b) - b
    print "(a, i0)", "dvr_grid iblank ", transfer(c_loc(v_dvr_grid%iblank), b) - b
    print "(a, i0)", "dvr_grid array_dims ", transfer(c_loc(v_dvr_grid%array_dims), b) - b
    print "(a, i0)", "dvr_grid array_first ", transfer(c_loc(v_dvr_grid%array_first), b) - b
    print "(a, i0)", "dvr_grid point_count ", transfer(c_loc(v_dvr_grid%point_count), b) - b
    print "(a, i0)", "dvr_grid index_type ", transfer(c_loc(v_dvr_grid%index_type), b) - b
    print "(a, i0)", "dvr_grid cell_count ", transfer(c_loc(v_dvr_grid%cell_count), b) - b
    print "(a, i0)", "dvr_grid cells ", transfer(c_loc(v_dvr_grid%cells), b) - b
    print "(a, i0)", "dvr_grid cell_types ", transfer(c_loc(v_dvr_grid%cell_types), b) - b
    print "(a, i0)", "dvr_grid scalar_on_cells ", transfer(c_loc(v_dvr_grid%scalar_on_cells), b) - b
    print "(a, i0)", "dvr_grid face_count ", transfer(c_loc(v_dvr_grid%face_count), b) - b
    print "(a, i0)", "dvr_grid face_offsets ", transfer(c_loc(v_dvr_grid%face_offsets), b) - b
    print "(a, i0)", "dvr_grid face_points ", transfer(c_loc(v_dvr_grid%face_points), b) - b
    print "(a, i0)", "dvr_grid owner ", transfer(c_loc(v_dvr_grid%owner), b) - b
    print "(a, i0)", "dvr_grid neighbour ", transfer(c_loc(v_dvr_grid%neighbour), b) - b
    print "(a, i0)", "dvr_grid internal_face_count ", transfer(c_loc(v_dvr_grid%internal_face_count), b) - b
    print "(a, i0)", "dvr_grid triangle_count ", transfer(c_loc(v_dvr_grid%triangle_count), b) - b
    print "(a, i0)", "dvr_grid triangles ", transfer(c_loc(v_dvr_grid%triangles), b) - b
    print "(a, i0)", "dvr_grid color ", transfer(c_loc(v_dvr_grid%color), b) - b
    print "(a, i0)", "dvr_scene_desc size ", c_sizeof(v_dvr_scene_desc)
    b = transfer(c_loc(v_dvr_scene_desc), b)
    print "(a, i0)", "dvr_scene_desc grids ", transfer(c_loc(v_dvr_scene_desc%grids), b) - b
    print "(a, i0)", "dvr_scene_desc grid_count ", transfer(c_loc(v_dvr_scene_desc%grid_count), b) - b
    print "(a, i0)", "dvr_scene_desc allocator ", transfer(c_loc(v_dvr_scene_desc%allocator), b) - b
    print "(a, i0)", "dvr_scene_desc kdtree_leaf_size ", transfer(c_loc(v_dvr_scene_desc%kdtree_leaf_size), b) - b
    print "(a, i0)", "dvr_scene_desc no_models ", transfer(c_loc(v_dvr_scene_desc%no_models), b) - b
    print "(a, i0)", "dvr_scene_desc hierarchy ", transfer(c_loc(v_dvr_scene_desc%hierarchy), b) - b
    print "(a, i0)", "dvr_scene_desc thread_count ", transfer(c_loc(v_dvr_scene_desc%thread_count), b) - b
    print "(a, i0)", "dvr_scene_info size ", c_sizeof(v_dvr_scene_info)
    b = transfer(c_loc(v_dvr_scene_info), b)
    print "(a, i0)", "dvr_scene_info bounds ", transfer(c_loc(v_dvr_scene_info%bounds), b) - b
    print "(a, i0)", "dvr_scene_info scalar_range ", transfer(c_loc(v_dvr_scene_info%scalar_range), b) - b
    print "(a, i0)", "dvr_scene_info vertex_count ", transfer(c_loc(v_dvr_scene_info%vertex_count), b) - b
    print "(a, i0)", "dvr_scene_info cell_count ", transfer(c_loc(v_dvr_scene_info%cell_count), b) - b
    print "(a, i0)", "dvr_scene_info hole_cell_count ", transfer(c_loc(v_dvr_scene_info%hole_cell_count), b) - b
    print "(a, i0)", "dvr_scene_info invalid_cell_count ", transfer(c_loc(v_dvr_scene_info%invalid_cell_count), b) - b
    print "(a, i0)", "dvr_scene_info polygon_count ", transfer(c_loc(v_dvr_scene_info%polygon_count), b) - b
    print "(a, i0)", "dvr_scene_info kdtree_nodes ", transfer(c_loc(v_dvr_scene_info%kdtree_nodes), b) - b
    print "(a, i0)", "dvr_scene_info kdtree_polygons ", transfer(c_loc(v_dvr_scene_info%kdtree_polygons), b) - b
    print "(a, i0)", "dvr_scene_info kdtree_bytes ", transfer(c_loc(v_dvr_scene_info%kdtree_bytes), b) - b
    print "(a, i0)", "dvr_scene_info models_bytes ", transfer(c_loc(v_dvr_scene_info%models_bytes), b) - b
    print "(a, i0)", "dvr_scene_info model_error_max ", transfer(c_loc(v_dvr_scene_info%model_error_max), b) - b
    print "(a, i0)", "dvr_scene_info seconds_kdtree ", transfer(c_loc(v_dvr_scene_info%seconds_kdtree), b) - b
    print "(a, i0)", "dvr_scene_info seconds_models ", transfer(c_loc(v_dvr_scene_info%seconds_models), b) - b
    print "(a, i0)", "dvr_scene_info bytes ", transfer(c_loc(v_dvr_scene_info%bytes), b) - b
    print "(a, i0)", "dvr_node_info size ", c_sizeof(v_dvr_node_info)
    b = transfer(c_loc(v_dvr_node_info), b)
    print "(a, i0)", "dvr_node_info index ", transfer(c_loc(v_dvr_node_info%index), b) - b
    print "(a, i0)", "dvr_node_info depth ", transfer(c_loc(v_dvr_node_info%depth), b) - b
    print "(a, i0)", "dvr_node_info region ", transfer(c_loc(v_dvr_node_info%region), b) - b
    print "(a, i0)", "dvr_node_info polygons ", transfer(c_loc(v_dvr_node_info%polygons), b) - b
    print "(a, i0)", "dvr_node_info is_leaf ", transfer(c_loc(v_dvr_node_info%is_leaf), b) - b
    print "(a, i0)", "dvr_node_info has_model ", transfer(c_loc(v_dvr_node_info%has_model), b) - b
    print "(a, i0)", "dvr_node_info corner ", transfer(c_loc(v_dvr_node_info%corner), b) - b
    print "(a, i0)", "dvr_node_info error ", transfer(c_loc(v_dvr_node_info%error), b) - b
    print "(a, i0)", "dvr_node_info data_min ", transfer(c_loc(v_dvr_node_info%data_min), b) - b
    print "(a, i0)", "dvr_node_info data_max ", transfer(c_loc(v_dvr_node_info%data_max), b) - b
    print "(a, i0)", "dvr_view size ", c_sizeof(v_dvr_view)
    b = transfer(c_loc(v_dvr_view), b)
    print "(a, i0)", "dvr_view rotate ", transfer(c_loc(v_dvr_view%rotate), b) - b
    print "(a, i0)", "dvr_view scale ", transfer(c_loc(v_dvr_view%scale), b) - b
    print "(a, i0)", "dvr_view translate ", transfer(c_loc(v_dvr_view%translate), b) - b
    print "(a, i0)", "dvr_view eye_distance ", transfer(c_loc(v_dvr_view%eye_distance), b) - b
    print "(a, i0)", "dvr_view projection ", transfer(c_loc(v_dvr_view%projection), b) - b
    print "(a, i0)", "dvr_view transform ", transfer(c_loc(v_dvr_view%transform), b) - b
    print "(a, i0)", "dvr_view has_restrict_box ", transfer(c_loc(v_dvr_view%has_restrict_box), b) - b
    print "(a, i0)", "dvr_view restrict_box ", transfer(c_loc(v_dvr_view%restrict_box), b) - b
    print "(a, i0)", "dvr_tf_point size ", c_sizeof(v_dvr_tf_point)
    b = transfer(c_loc(v_dvr_tf_point), b)
    print "(a, i0)", "dvr_tf_point value ", transfer(c_loc(v_dvr_tf_point%value), b) - b
    print "(a, i0)", "dvr_tf_point r ", transfer(c_loc(v_dvr_tf_point%r), b) - b
    print "(a, i0)", "dvr_tf_point g ", transfer(c_loc(v_dvr_tf_point%g), b) - b
    print "(a, i0)", "dvr_tf_point b ", transfer(c_loc(v_dvr_tf_point%b), b) - b
    print "(a, i0)", "dvr_tf_point tau ", transfer(c_loc(v_dvr_tf_point%tau), b) - b
    print "(a, i0)", "dvr_transfer_function size ", c_sizeof(v_dvr_transfer_function)
    b = transfer(c_loc(v_dvr_transfer_function), b)
    print "(a, i0)", "dvr_transfer_function points ", transfer(c_loc(v_dvr_transfer_function%points), b) - b
    print "(a, i0)", "dvr_transfer_function point_count ", transfer(c_loc(v_dvr_transfer_function%point_count), b) - b
    print "(a, i0)", "dvr_image size ", c_sizeof(v_dvr_image)
    b = transfer(c_loc(v_dvr_image), b)
    print "(a, i0)", "dvr_image width ", transfer(c_loc(v_dvr_image%width), b) - b
    print "(a, i0)", "dvr_image height ", transfer(c_loc(v_dvr_image%height), b) - b
    print "(a, i0)", "dvr_image rgba ", transfer(c_loc(v_dvr_image%rgba), b) - b
    print "(a, i0)", "dvr_render_desc size ", c_sizeof(v_dvr_render_desc)
    b = transfer(c_loc(v_dvr_render_desc), b)
    print "(a, i0)", "dvr_render_desc view ", transfer(c_loc(v_dvr_render_desc%view), b) - b
    print "(a, i0)", "dvr_render_desc tf ", transfer(c_loc(v_dvr_render_desc%tf), b) - b
    print "(a, i0)", "dvr_render_desc segment_rule ", transfer(c_loc(v_dvr_render_desc%segment_rule), b) - b
    print "(a, i0)", "dvr_render_desc no_culling ", transfer(c_loc(v_dvr_render_desc%no_culling), b) - b
    print "(a, i0)", "dvr_render_desc transparency_epsilon ", transfer(c_loc(v_dvr_render_desc%transparency_epsilon), b) - b
    print "(a, i0)", "dvr_render_desc thread_count ", transfer(c_loc(v_dvr_render_desc%thread_count), b) - b
    print "(a, i0)", "dvr_render_desc progress ", transfer(c_loc(v_dvr_render_desc%progress), b) - b
    print "(a, i0)", "dvr_render_desc progress_user ", transfer(c_loc(v_dvr_render_desc%progress_user), b) - b
    print "(a, i0)", "dvr_render_desc preview ", transfer(c_loc(v_dvr_render_desc%preview), b) - b
    print "(a, i0)", "dvr_render_desc preview_error ", transfer(c_loc(v_dvr_render_desc%preview_error), b) - b
    print "(a, i0)", "dvr_render_desc preview_box_pixels ", transfer(c_loc(v_dvr_render_desc%preview_box_pixels), b) - b
    print "(a, i0)", "dvr_render_desc preview_measure ", transfer(c_loc(v_dvr_render_desc%preview_measure), b) - b
    print "(a, i0)", "dvr_render_stats size ", c_sizeof(v_dvr_render_stats)
    b = transfer(c_loc(v_dvr_render_stats), b)
    print "(a, i0)", "dvr_render_stats width ", transfer(c_loc(v_dvr_render_stats%width), b) - b
    print "(a, i0)", "dvr_render_stats height ", transfer(c_loc(v_dvr_render_stats%height), b) - b
    print "(a, i0)", "dvr_render_stats polygons_total ", transfer(c_loc(v_dvr_render_stats%polygons_total), b) - b
    print "(a, i0)", "dvr_render_stats polygons_in_ybuckets ", transfer(c_loc(v_dvr_render_stats%polygons_in_ybuckets), b) - b
    print "(a, i0)", "dvr_render_stats polygons_behind_eye ", transfer(c_loc(v_dvr_render_stats%polygons_behind_eye), b) - b
    print "(a, i0)", "dvr_render_stats fragments ", transfer(c_loc(v_dvr_render_stats%fragments), b) - b
    print "(a, i0)", "dvr_render_stats segments ", transfer(c_loc(v_dvr_render_stats%segments), b) - b
    print "(a, i0)", "dvr_render_stats pixels_terminated ", transfer(c_loc(v_dvr_render_stats%pixels_terminated), b) - b
    print "(a, i0)", "dvr_render_stats seconds_transform ", transfer(c_loc(v_dvr_render_stats%seconds_transform), b) - b
    print "(a, i0)", "dvr_render_stats seconds_ybuckets ", transfer(c_loc(v_dvr_render_stats%seconds_ybuckets), b) - b
    print "(a, i0)", "dvr_render_stats seconds_scanlines ", transfer(c_loc(v_dvr_render_stats%seconds_scanlines), b) - b
    print "(a, i0)", "dvr_render_stats seconds_total ", transfer(c_loc(v_dvr_render_stats%seconds_total), b) - b
    print "(a, i0)", "dvr_render_stats seconds_hierarchy ", transfer(c_loc(v_dvr_render_stats%seconds_hierarchy), b) - b
    print "(a, i0)", "dvr_render_stats peak_bytes ", transfer(c_loc(v_dvr_render_stats%peak_bytes), b) - b
    print "(a, i0)", "dvr_render_stats bytes_vertices ", transfer(c_loc(v_dvr_render_stats%bytes_vertices), b) - b
    print "(a, i0)", "dvr_render_stats bytes_ybuckets ", transfer(c_loc(v_dvr_render_stats%bytes_ybuckets), b) - b
    print "(a, i0)", "dvr_render_stats bytes_scanlines ", transfer(c_loc(v_dvr_render_stats%bytes_scanlines), b) - b
    print "(a, i0)", "dvr_render_stats threads ", transfer(c_loc(v_dvr_render_stats%threads), b) - b
    print "(a, i0)", "dvr_render_stats nodes_modelled ", transfer(c_loc(v_dvr_render_stats%nodes_modelled), b) - b
    print "(a, i0)", "dvr_render_stats model_boxes ", transfer(c_loc(v_dvr_render_stats%model_boxes), b) - b
    print "(a, i0)", "dvr_render_stats model_lookups ", transfer(c_loc(v_dvr_render_stats%model_lookups), b) - b
end program layout
