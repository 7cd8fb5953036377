# quadmpc package configuration: find_package(quadmpc REQUIRED COMPONENTS <drop> ...).
# Every installed drop puts its targets file beside this one (the file is the same for all
# drops); each requested component is a drop name and gives the target quadmpc::<drop>.
if(NOT quadmpc_FIND_COMPONENTS)
  set(quadmpc_FIND_COMPONENTS qmpc)
endif()
foreach(_quadmpc_drop IN LISTS quadmpc_FIND_COMPONENTS)
  set(_quadmpc_file "${CMAKE_CURRENT_LIST_DIR}/quadmpc-${_quadmpc_drop}-targets.cmake")
  if(EXISTS "${_quadmpc_file}")
    include("${_quadmpc_file}")
    set(quadmpc_${_quadmpc_drop}_FOUND TRUE)
  else()
    set(quadmpc_${_quadmpc_drop}_FOUND FALSE)
    if(quadmpc_FIND_REQUIRED_${_quadmpc_drop})
      set(quadmpc_FOUND FALSE)
      set(quadmpc_NOT_FOUND_MESSAGE "quadmpc drop '${_quadmpc_drop}' is not installed")
    endif()
  endif()
endforeach()
