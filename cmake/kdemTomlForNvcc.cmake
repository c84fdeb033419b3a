# kdem_toml_for_nvcc(<toml_include_dir> <out_var>)
#
# In a CUDA build every translation unit that includes Kokkos goes through nvcc, the scene
# reader's too (it includes toml++). nvcc 13's front end mistranslates toml++ 3's
# table::for_each / array::for_each: inside their generic lambdas,
#   using return_type = decltype(static_cast<Func&&>(visitor)(... v ...));
# comes out as host code that g++ rejects ("'__T0' was not declared in this scope", "invalid
# use of 'auto'"), whether or not for_each is used. std::invoke_result_t names the same type
# without the lambda's parameter, which nvcc translates correctly. So for nvcc builds this
# copies <toml_include_dir>/toml++ into the build tree with those five aliases rewritten and
# sets <out_var> to the copy's directory; otherwise <out_var> is <toml_include_dir>.
function(kdem_toml_for_nvcc toml_dir out_var)
  set(${out_var} "${toml_dir}" PARENT_SCOPE)
  if(NOT ("CUDA" IN_LIST Kokkos_DEVICES AND Kokkos_CXX_COMPILER_ID STREQUAL "NVIDIA"))
    return()
  endif()
  set(_dst "${PROJECT_BINARY_DIR}/toml-for-nvcc")
  file(REMOVE_RECURSE "${_dst}")
  file(COPY "${toml_dir}/toml++" DESTINATION "${_dst}")
  set(_ws "[ \t\r\n]*")
  set(_call "decltype\\(static_cast<Func&&>\\(${_ws}visitor\\)\\(")
  set(_n 0)
  foreach(_file table.h array.h)
    set(_path "${_dst}/toml++/impl/${_file}")
    if(NOT EXISTS "${_path}")
      continue()
    endif()
    file(READ "${_path}" _text)
    set(_before "${_text}")
    string(REGEX REPLACE "${_call}static_cast<const key&>\\(kvp\\.first\\),${_ws}static_cast<value_ref>\\(v\\)\\)\\)"
           "std::invoke_result_t<Func&&, const key&, value_ref>" _text "${_text}")
    string(REGEX REPLACE "${_call}static_cast<value_ref>\\(v\\)\\)\\)"
           "std::invoke_result_t<Func&&, value_ref>" _text "${_text}")
    string(REGEX REPLACE "${_call}static_cast<elem_ref>\\(elem\\),${_ws}i\\)\\)"
           "std::invoke_result_t<Func&&, elem_ref, size_t&>" _text "${_text}")
    string(REGEX REPLACE "${_call}i,${_ws}static_cast<elem_ref>\\(elem\\)\\)\\)"
           "std::invoke_result_t<Func&&, size_t&, elem_ref>" _text "${_text}")
    string(REGEX REPLACE "${_call}static_cast<elem_ref>\\(elem\\)\\)\\)"
           "std::invoke_result_t<Func&&, elem_ref>" _text "${_text}")
    if(NOT _text STREQUAL _before)
      file(WRITE "${_path}" "${_text}")
      string(REGEX MATCHALL "std::invoke_result_t<Func&&, [^>]*>" _hits "${_text}")
      list(LENGTH _hits _h)
      math(EXPR _n "${_n} + ${_h}")
    endif()
  endforeach()
  message(STATUS "toml++ for nvcc: ${_dst} (${_n} for_each return types rewritten with std::invoke_result_t)")
  set(${out_var} "${_dst}" PARENT_SCOPE)
endfunction()
