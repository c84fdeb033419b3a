# kdem_optional_dependency(<OPTION> <Package> DESCRIPTION <text> PURPOSE <text>
#                          [REQUIRES <var>...] FIND_ARGS <find_package arguments...>)
#
# One helper for every optional dependency:
#   - unless the user switched <OPTION> OFF, find_package(<Package> <FIND_ARGS> QUIET) runs;
#   - <OPTION> defaults to ON when the package was found (and every REQUIRES variable is true),
#     OFF otherwise;
#   - <OPTION>=ON with the package missing is a configure error (no silent fallback);
#   - the package and the option both show up in the feature summary.
# It is a macro so that the package's variables and imported targets reach the caller.
include(FeatureSummary)

macro(kdem_optional_dependency _kod_option _kod_package)
  cmake_parse_arguments(_kod "" "DESCRIPTION;PURPOSE" "FIND_ARGS;REQUIRES" ${ARGN})
  if(DEFINED ${_kod_option} AND NOT ${_kod_option})
    message(STATUS "${_kod_option}=OFF: not looking for ${_kod_package}")
    set(_kod_found FALSE)
  else()
    find_package(${_kod_package} ${_kod_FIND_ARGS})
    set(_kod_found ${${_kod_package}_FOUND})
    foreach(_kod_req IN ITEMS ${_kod_REQUIRES})
      if(NOT ${_kod_req})
        message(STATUS "${_kod_option}: ${_kod_package} not usable (${_kod_req} is false)")
        set(_kod_found FALSE)
      endif()
    endforeach()
    if(NOT _kod_found)
      set(_kod_found FALSE)
    endif()
  endif()
  option(${_kod_option} "${_kod_DESCRIPTION} (default: ON when ${_kod_package} is found)" ${_kod_found})
  if(${_kod_option} AND NOT _kod_found)
    message(FATAL_ERROR "${_kod_option} is ON but ${_kod_package} was not found or not usable "
      "(find_package(${_kod_package} ${_kod_FIND_ARGS}); requires: ${_kod_REQUIRES}). "
      "Install it (scripts/setup.sh), "
      "point CMAKE_PREFIX_PATH at it, or configure with -D${_kod_option}=OFF.")
  endif()
  set_package_properties(${_kod_package} PROPERTIES TYPE OPTIONAL PURPOSE "${_kod_PURPOSE}")
  add_feature_info(${_kod_option} ${_kod_option} "${_kod_DESCRIPTION}")
  unset(_kod_found)
endmacro()
