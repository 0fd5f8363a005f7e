# Finds OpenCV from Debian's per-module -dev packages (libopencv-core-dev, ...),
# which ship headers and libraries but not OpenCVConfig.cmake (that comes only
# with the much larger libopencv-dev meta package). Defines OpenCV::<component>.
#
#   find_package(OpenCVComponents REQUIRED COMPONENTS core imgproc imgcodecs)

find_path(OpenCVComponents_INCLUDE_DIR opencv2/core.hpp PATH_SUFFIXES opencv4)
set(_ocv_required OpenCVComponents_INCLUDE_DIR)
foreach(_c IN LISTS OpenCVComponents_FIND_COMPONENTS)
  find_library(OpenCVComponents_${_c}_LIBRARY NAMES opencv_${_c})
  list(APPEND _ocv_required OpenCVComponents_${_c}_LIBRARY)
  if(OpenCVComponents_${_c}_LIBRARY)
    set(OpenCVComponents_${_c}_FOUND TRUE)
  endif()
endforeach()

include(FindPackageHandleStandardArgs)
find_package_handle_standard_args(OpenCVComponents REQUIRED_VARS ${_ocv_required} HANDLE_COMPONENTS)

if(OpenCVComponents_FOUND)
  foreach(_c IN LISTS OpenCVComponents_FIND_COMPONENTS)
    if(NOT TARGET OpenCV::${_c})
      add_library(OpenCV::${_c} UNKNOWN IMPORTED)
      set_target_properties(OpenCV::${_c} PROPERTIES
        IMPORTED_LOCATION "${OpenCVComponents_${_c}_LIBRARY}"
        INTERFACE_INCLUDE_DIRECTORIES "${OpenCVComponents_INCLUDE_DIR}")
    endif()
  endforeach()
endif()
