#pragma once
// Read a VTK XML poly data file back with VTK's own readers (tests of io/vtk_output): .vtp with
// vtkXMLPolyDataReader, .pvtp with vtkXMLPPolyDataReader (all pieces; `pieces` >= 0 also
// requires that many). Fails the test on a reader error.
#include <catch2/catch_test_macros.hpp>

#include <vtkNew.h>
#include <vtkPolyData.h>
#include <vtkSmartPointer.h>
#include <vtkXMLPPolyDataReader.h>
#include <vtkXMLPolyDataReader.h>

#include <filesystem>

namespace kdem::test {

inline vtkSmartPointer<vtkPolyData> read_polydata(const std::filesystem::path& p, int pieces = -1) {
  if (p.extension() == ".pvtp") {
    vtkNew<vtkXMLPPolyDataReader> r;
    r->SetFileName(p.string().c_str());
    r->Update();
    REQUIRE(r->GetErrorCode() == 0);
    if (pieces >= 0) REQUIRE(r->GetNumberOfPieces() == pieces);
    return vtkSmartPointer<vtkPolyData>(r->GetOutput());
  }
  vtkNew<vtkXMLPolyDataReader> r;
  r->SetFileName(p.string().c_str());
  r->Update();
  REQUIRE(r->GetErrorCode() == 0);
  return vtkSmartPointer<vtkPolyData>(r->GetOutput());
}

}  // namespace kdem::test
