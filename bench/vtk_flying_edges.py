#!/usr/bin/python3
"""Reference throughput: vtkDiscreteFlyingEdges3D on the volume bench_marching_cubes writes.

Usage: /usr/bin/python3 bench/vtk_flying_edges.py [path] [nx ny nz] [threads]
(defaults: /tmp/pelvimesh_mc_256.raw 256 256 256 1). Raw uint8, i fastest.
Prints the best of several runs, wall and process CPU time, in ms and Mvoxels/s, with the
triangle count (CPU time is the fair figure on a loaded machine).
"""
import sys
import time

import numpy as np
import vtk
from vtk.util import numpy_support


def main():
    path = sys.argv[1] if len(sys.argv) > 1 else "/tmp/pelvimesh_mc_256.raw"
    dims = [int(x) for x in sys.argv[2:5]] if len(sys.argv) > 4 else [256, 256, 256]
    threads = int(sys.argv[5]) if len(sys.argv) > 5 else 1
    data = np.fromfile(path, dtype=np.uint8)
    assert data.size == dims[0] * dims[1] * dims[2], "size does not match dims"

    vtk.vtkSMPTools.Initialize(threads)
    image = vtk.vtkImageData()
    image.SetDimensions(*dims)
    scalars = numpy_support.numpy_to_vtk(data, deep=True, array_type=vtk.VTK_UNSIGNED_CHAR)
    image.GetPointData().SetScalars(scalars)

    best = float("inf")
    best_cpu = float("inf")
    triangles = 0
    for _ in range(7):
        fe = vtk.vtkDiscreteFlyingEdges3D()
        fe.SetInputData(image)
        fe.SetValue(0, 1)
        fe.ComputeNormalsOff()
        fe.ComputeGradientsOff()
        fe.ComputeScalarsOff()
        t0 = time.perf_counter()
        c0 = time.process_time()
        fe.Update()
        best = min(best, time.perf_counter() - t0)
        best_cpu = min(best_cpu, time.process_time() - c0)
        triangles = fe.GetOutput().GetNumberOfCells()
    print(f"vtkDiscreteFlyingEdges3D VTK {vtk.vtkVersion.GetVTKVersion()} backend "
          f"{vtk.vtkSMPTools.GetBackend()} threads {vtk.vtkSMPTools.GetEstimatedNumberOfThreads()}: "
          f"wall {best * 1e3:.1f} ms ({data.size / best * 1e-6:.0f} Mvoxels/s), "
          f"cpu {best_cpu * 1e3:.1f} ms ({data.size / best_cpu * 1e-6:.0f} Mvoxels/s), {triangles} triangles")


if __name__ == "__main__":
    main()
