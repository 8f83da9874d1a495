# vtk_bluntfin.py DATA_DIR: times VTK's CPU ray caster for unstructured grids
# (vtkUnstructuredGridVolumeRayCastMapper, linear integrator) on the blunt fin,
# 500 x 500, off screen, for a side-by-side figure with dvr's command line:
#
#     python3 tools/vtk_bluntfin.py ../shared/data
#     build/dvr --xyz ../shared/data/bluntfin/bluntfinxyz.bin \
#               --q ../shared/data/bluntfin/bluntfinq.bin --rotate -90,-10,0 \
#               --size 500x500 --threads 2 --stats job.json --out fin.png
#
# Needs VTK's Python wheel (pip install vtk); nothing in make test uses it. The
# curvilinear grid goes to VTK as tetrahedra (vtkDataSetTriangleFilter), the
# transfer function follows dvr's built-in one in shape. Prints the time of each
# Render() call: the first includes VTK's set-up, the later ones reuse it.
import statistics
import sys
import time

import vtk


def main(data):
    r = vtk.vtkMultiBlockPLOT3DReader()
    r.SetXYZFileName(data + "/bluntfin/bluntfinxyz.bin")
    r.SetQFileName(data + "/bluntfin/bluntfinq.bin")
    r.SetScalarFunctionNumber(100)                  # density
    r.Update()
    tets = vtk.vtkDataSetTriangleFilter()
    tets.SetInputData(r.GetOutput().GetBlock(0))
    tets.Update()
    ug = tets.GetOutput()
    lo, hi = ug.GetPointData().GetScalars().GetRange()
    colour = vtk.vtkColorTransferFunction()
    opacity = vtk.vtkPiecewiseFunction()
    rgb = [(0.1, 0.2, 0.9), (0.0, 0.75, 1.0), (0.2, 0.9, 0.3), (1.0, 0.9, 0.1), (1.0, 0.5, 0.0),
           (0.95, 0.1, 0.05)]
    for i, c in enumerate(rgb):
        v = lo + (hi - lo) * i / 5
        colour.AddRGBPoint(v, *c)
        opacity.AddPoint(v, [0.02, 0.25, 0.5, 0.75, 0.9, 1.0][i])
    prop = vtk.vtkVolumeProperty()
    prop.SetColor(colour)
    prop.SetScalarOpacity(opacity)
    mapper = vtk.vtkUnstructuredGridVolumeRayCastMapper()
    mapper.SetInputData(ug)
    mapper.SetRayIntegrator(vtk.vtkUnstructuredGridLinearRayIntegrator())
    mapper.AutoAdjustSampleDistancesOff()           # every pixel, every time
    mapper.SetImageSampleDistance(1.0)
    volume = vtk.vtkVolume()
    volume.SetMapper(mapper)
    volume.SetProperty(prop)
    ren = vtk.vtkRenderer()
    ren.AddVolume(volume)
    win = vtk.vtkRenderWindow()
    win.SetOffScreenRendering(1)
    win.AddRenderer(ren)
    win.SetSize(500, 500)
    ren.ResetCamera()
    cam = ren.GetActiveCamera()
    cam.Elevation(-10)
    cam.Azimuth(-90)
    times = []
    for _ in range(4):
        cam.Azimuth(0.01)                           # a new view each time
        t0 = time.perf_counter()
        win.Render()
        times.append(time.perf_counter() - t0)
    print("VTK %s, %d tetrahedra, %d threads: Render() %s s; first %.3f s, median of the rest %.3f s"
          % (vtk.vtkVersion.GetVTKVersion(), ug.GetNumberOfCells(), mapper.GetNumberOfThreads(),
             ", ".join("%.3f" % t for t in times), times[0], statistics.median(times[1:])))


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "../shared/data")
