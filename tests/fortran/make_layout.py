#!/usr/bin/env python3
"""make_layout.py: writes layout.c and layout.f90, which print the size of every public struct of
dvr.h and the offset and size of each of its fields, from C (offsetof) and from the Fortran module
(c_sizeof, c_loc). tests/test_fortran.sh compares their output. The field lists below name every
field of dvr.h's structs: a field missing from tools/dvr.f90 fails to compile there, a field
missing here still changes the size."""
S = {
    'dvr_error': ['code', 'message'],
    'dvr_allocator': ['alloc', 'free', 'user'],
    'dvr_grid': ['kind', 'type', 'ni', 'nj', 'nk', 'x', 'y', 'z', 'scalar', 'iblank', 'array_dims',
                 'array_first', 'point_count', 'index_type', 'cell_count', 'cells', 'cell_types',
                 'scalar_on_cells', 'face_count', 'face_offsets', 'face_points', 'owner', 'neighbour',
                 'internal_face_count', 'triangle_count', 'triangles', 'color'],
    'dvr_scene_desc': ['grids', 'grid_count', 'allocator', 'kdtree_leaf_size', 'no_models',
                       'hierarchy', 'thread_count'],
    'dvr_scene_info': ['bounds', 'scalar_range', 'vertex_count', 'cell_count', 'hole_cell_count',
                       'invalid_cell_count', 'polygon_count', 'kdtree_nodes', 'kdtree_polygons',
                       'kdtree_bytes', 'models_bytes', 'model_error_max', 'seconds_kdtree',
                       'seconds_models', 'bytes'],
    'dvr_node_info': ['index', 'depth', 'region', 'polygons', 'is_leaf', 'has_model', 'corner',
                      'error', 'data_min', 'data_max'],
    'dvr_view': ['rotate', 'scale', 'translate', 'eye_distance', 'projection', 'transform',
                 'has_restrict_box', 'restrict_box', 'has_view_box', 'view_box'],
    'dvr_tf_point': ['value', 'r', 'g', 'b', 'tau'],
    'dvr_transfer_function': ['points', 'point_count'],
    'dvr_image': ['width', 'height', 'rgba'],
    'dvr_render_desc': ['view', 'tf', 'segment_rule', 'no_culling', 'transparency_epsilon',
                        'thread_count', 'progress', 'progress_user', 'preview', 'preview_error',
                        'preview_box_pixels', 'preview_measure'],
    'dvr_render_stats': ['width', 'height', 'polygons_total', 'polygons_in_ybuckets',
                         'polygons_behind_eye', 'fragments', 'segments', 'pixels_terminated',
                         'seconds_transform', 'seconds_ybuckets', 'seconds_scanlines',
                         'seconds_total', 'seconds_hierarchy', 'peak_bytes', 'bytes_vertices',
                         'bytes_ybuckets', 'bytes_scanlines', 'threads', 'nodes_modelled',
                         'model_boxes', 'model_lookups'],
}

c = ['/* layout.c: every public struct of dvr.h, its size and each field\'s offset, one per line.',
     '   layout.f90 prints the same of the Fortran module\'s types; tests/test_fortran.sh compares',
     '   the two. Written by make_layout.py. */',
     '#include <stddef.h>', '#include <stdio.h>', '#include "dvr.h"', '',
     '#define F(s, f) printf(#s " " #f " %zu %zu\\n", offsetof(s, f), sizeof(((s *)0)->f))', '', 'int main(void)', '{']
f = ['! layout.f90: the sizes and field offsets of the Fortran module\'s types (see layout.c).',
     '! Written by make_layout.py.', 'program layout', '    use dvr', '    implicit none']
for s in S:
    f.append('    type(%s), target :: v_%s' % (s, s))
f.append('    integer(c_intptr_t) :: b')
for s, fields in S.items():
    c.append('    printf("%s size %%zu\\n", sizeof(%s));' % (s, s))
    f.append('    print "(a, i0)", "%s size ", c_sizeof(v_%s)' % (s, s))
    f.append('    b = transfer(c_loc(v_%s), b)' % s)
    for x in fields:
        c.append('    F(%s, %s);' % (s, x))
        f.append('    print "(a, i0, a, i0)", "%s %s ", &\n'
                 '        transfer(c_loc(v_%s%%%s), b) - b, " ", c_sizeof(v_%s%%%s)' % (s, x, s, x, s, x))
c += ['    return 0;', '}']
f.append('end program layout')
open('layout.c', 'w').write('\n'.join(c) + '\n')
open('layout.f90', 'w').write('\n'.join(f) + '\n')
