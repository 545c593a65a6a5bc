# Checks the folder rules of docs/ARCHITECTURE.md on a source tree:
#  1. every #include of a project header points to the file's own folder or to a folder of a
#     strictly lower layer (so the folder graph has no cycle: ranks only decrease along an edge);
#  2. OpenCV headers are reached (directly or through project headers) only from the folders that
#     may use OpenCV, Eigen only from those that may use Eigen;
#  3. no CMakeLists.txt outside the test rigs (tests/, bench/, fuzz/, cross/) compiles a source
#     file of another folder.
# Usage: cmake -DROOT=<tree> [-DFOLDER=<folder>] [-DEXPECT=kind,kind...] -P check_layers.cmake
# FOLDER limits the verdict to the files of one folder (one CTest per folder).
# Without EXPECT it passes when the tree is clean and prints the folder graph. With EXPECT (the
# positive control on tests/architecture/fixture) it passes only when a violation of every listed
# kind (upward, unknown, opencv, eigen, foreign-source) was found.
cmake_minimum_required(VERSION 3.20)

# Layers, lowest first: "folder|what it may use" (comma-separated). A folder may include its own
# headers and those of the folders it may use; each of those must come earlier in this table.
set(layers
  "schemas|"
  "runtime|schemas"
  "formats|runtime,schemas"
  "host|formats,runtime"
  "firmware_sim|host,formats,runtime"
  "toolchain/synth|host,formats,runtime"
  "toolchain/bootstrap|host,formats,runtime"
  "toolchain/review|host,formats,runtime"
  "toolchain/nn|host,formats,runtime"
  "toolchain/train|toolchain/nn,host,formats,runtime"
  "toolchain/export|toolchain/train,toolchain/nn,host,formats,runtime,schemas"
  "toolchain/onnx|toolchain/export,host,formats,runtime"
  "toolchain/report|toolchain/train,toolchain/review,host,formats,runtime"
  "toolchain/cli|toolchain/report,toolchain/onnx,toolchain/export,toolchain/train,toolchain/nn,toolchain/review,toolchain/bootstrap,toolchain/synth,firmware_sim,host,formats,runtime"
  "bench|toolchain/export,toolchain/train,toolchain/nn,toolchain/bootstrap,toolchain/synth,firmware_sim,host,formats,runtime,schemas"
  "tests|*"
  "fuzz|tests,toolchain/onnx,toolchain/export,host,formats,runtime,schemas"
  "cross|tests,toolchain/export,formats,runtime,schemas")
set(opencv_ok "toolchain/synth;toolchain/bootstrap;tests;bench")
set(eigen_ok "toolchain/nn;toolchain/train;toolchain/export;toolchain/report;toolchain/cli;tests;bench")
set(eigen_direct_ok "toolchain/nn;toolchain/train;toolchain/export;tests;bench")

set(folders "")
set(rank 0)
foreach(entry IN LISTS layers)
  string(REPLACE "|" ";" parts "${entry}")
  string(REPLACE "," ";" parts "${parts}")
  list(GET parts 0 f)
  list(LENGTH parts n)
  set(deps "")
  if(n GREATER 1)
    list(SUBLIST parts 1 -1 deps)
  endif()
  list(APPEND folders ${f})
  set(rank_${f} ${rank})
  set(deps_${f} ${deps})
  math(EXPR rank "${rank} + 1")
endforeach()
# The rule table itself: every allowed dependency has a lower rank (hence no cycle is possible).
foreach(f IN LISTS folders)
  foreach(d IN LISTS deps_${f})
    if(NOT d STREQUAL "*" AND NOT "${rank_${d}}" LESS "${rank_${f}}")
      message(FATAL_ERROR "rule table: ${f} may use ${d}, which is not below it")
    endif()
  endforeach()
endforeach()

# The folder a path (relative to ROOT) belongs to: the longest matching prefix.
function(folder_of path out)
  set(best "")
  foreach(f IN LISTS folders)
    string(LENGTH "${f}" len)
    string(SUBSTRING "${path}" 0 ${len} head)
    string(LENGTH "${best}" best_len)
    if(head STREQUAL f AND len GREATER best_len)
      string(SUBSTRING "${path}/" ${len} 1 next)
      if(next STREQUAL "/")
        set(best ${f})
      endif()
    endif()
  endforeach()
  set(${out} "${best}" PARENT_SCOPE)
endfunction()

file(GLOB_RECURSE sources RELATIVE ${ROOT} ${ROOT}/*.h ${ROOT}/*.hpp ${ROOT}/*.cc ${ROOT}/*.c ${ROOT}/*.cpp)
list(FILTER sources EXCLUDE REGEX "^(build|\\.git|tests/architecture/fixture)/")
if(NOT ROOT MATCHES "fixture")
  list(FILTER sources EXCLUDE REGEX "/fixture/|_fixture/")
endif()

set(violations "")
set(kinds "")
function(violation kind text)
  string(REPLACE ";" ", " text "${text}")
  set(violations ${violations} "${kind}: ${text}" PARENT_SCOPE)
  set(kinds ${kinds} ${kind} PARENT_SCOPE)
endfunction()

# Pass 1: direct includes, per file.
foreach(src IN LISTS sources)
  string(MAKE_C_IDENTIFIER "${src}" id)
  file(STRINGS ${ROOT}/${src} lines REGEX "^[ \t]*#[ \t]*include[ \t]*[<\"]")
  set(inc_${id} "")
  set(ext_${id} "")
  foreach(l IN LISTS lines)
    if(l MATCHES "#[ \t]*include[ \t]*\"([^\"]+)\"")
      set(h ${CMAKE_MATCH_1})
      get_filename_component(dir ${src} DIRECTORY)
      if(EXISTS ${ROOT}/${dir}/${h})
        get_filename_component(target ${dir}/${h} ABSOLUTE BASE_DIR /)
        string(REGEX REPLACE "^/" "" target "${target}")
      elseif(h MATCHES "^trajcast/")
        set(target runtime/include/${h})
      elseif(h STREQUAL "trajcast_model_generated.h")
        set(target schemas/trajcast_model.fbs)
      elseif(EXISTS ${ROOT}/${h})
        set(target ${h})
      else()
        set(target "")
        # Generated or build-tree headers are named here when they appear.
      endif()
      if(target)
        list(APPEND inc_${id} ${target})
      endif()
    elseif(l MATCHES "#[ \t]*include[ \t]*<opencv2/")
      list(APPEND ext_${id} opencv)
    elseif(l MATCHES "#[ \t]*include[ \t]*<(Eigen|unsupported/Eigen)/")
      list(APPEND ext_${id} eigen)
    endif()
  endforeach()
endforeach()

# Rule 1 and the graph.
set(edges "")
foreach(src IN LISTS sources)
  string(MAKE_C_IDENTIFIER "${src}" id)
  folder_of(${src} from)
  if(from STREQUAL "")
    get_filename_component(top ${src} DIRECTORY)
    if(NOT top STREQUAL "" AND NOT src MATCHES "^(cmake|scripts|workflow|docs)/")
      violation(unknown "${src} is in no folder of the rule table")
    endif()
    continue()
  endif()
  foreach(target IN LISTS inc_${id})
    folder_of(${target} to)
    if(to STREQUAL from OR to STREQUAL "")
      continue()
    endif()
    list(APPEND edges "${from} -> ${to}")
    if("*" IN_LIST deps_${from})
      continue()
    endif()
    if(NOT to IN_LIST deps_${from})
      violation(upward "${src} includes ${target}: ${from} may not use ${to}")
    endif()
  endforeach()
  foreach(e IN LISTS ext_${id})
    if(e STREQUAL "eigen" AND NOT from IN_LIST eigen_direct_ok)
      violation(eigen "${src} includes Eigen directly (allowed in ${eigen_direct_ok} only)")
    endif()
  endforeach()
endforeach()

# Rule 2: what each file reaches through project headers (fixpoint over the include graph).
set(changed TRUE)
foreach(src IN LISTS sources)
  string(MAKE_C_IDENTIFIER "${src}" id)
  set(reach_${id} ${ext_${id}})
endforeach()
while(changed)
  set(changed FALSE)
  foreach(src IN LISTS sources)
    string(MAKE_C_IDENTIFIER "${src}" id)
    foreach(target IN LISTS inc_${id})
      string(MAKE_C_IDENTIFIER "${target}" tid)
      foreach(e IN LISTS reach_${tid})
        if(NOT e IN_LIST reach_${id})
          list(APPEND reach_${id} ${e})
          set(changed TRUE)
        endif()
      endforeach()
    endforeach()
  endforeach()
endwhile()
foreach(src IN LISTS sources)
  string(MAKE_C_IDENTIFIER "${src}" id)
  folder_of(${src} from)
  if(from STREQUAL "")
    continue()
  endif()
  if("opencv" IN_LIST reach_${id} AND NOT from IN_LIST opencv_ok)
    violation(opencv "${src} reaches OpenCV headers (allowed in ${opencv_ok} only)")
  endif()
  if("eigen" IN_LIST reach_${id} AND NOT from IN_LIST eigen_ok)
    violation(eigen "${src} reaches Eigen headers (allowed in ${eigen_ok} only)")
  endif()
endforeach()

# Rule 3: CMakeLists.txt compile only their own folder's sources (tests/ and bench/ may reach).
file(GLOB_RECURSE lists RELATIVE ${ROOT} ${ROOT}/CMakeLists.txt ${ROOT}/*/CMakeLists.txt)
list(FILTER lists EXCLUDE REGEX "^(build|\\.git|tests|bench|fuzz|cross)/")
foreach(cm IN LISTS lists)
  file(STRINGS ${ROOT}/${cm} lines)
  foreach(l IN LISTS lines)
    string(REGEX REPLACE "#.*" "" code "${l}")
    if(code MATCHES "\\.\\./[^ )]*\\.(cc|c|cpp|h)" OR code MATCHES "\\$\\{PROJECT_SOURCE_DIR\\}/[^ )]*\\.(cc|c|cpp)")
      violation(foreign-source "${cm} compiles a source of another folder: ${code}")
    endif()
  endforeach()
endforeach()

if(DEFINED FOLDER)
  set(mine "")
  foreach(v IN LISTS violations)
    if(v MATCHES "^[a-z-]+: ([^ ]+)")
      folder_of("${CMAKE_MATCH_1}" vf)
      if(vf STREQUAL FOLDER)
        list(APPEND mine "${v}")
      endif()
    endif()
  endforeach()
  set(violations ${mine})
  list(FILTER edges INCLUDE REGEX "^${FOLDER} -> ")
endif()
list(REMOVE_DUPLICATES edges)
list(SORT edges)
if(DEFINED EXPECT)
  string(REPLACE "," ";" EXPECT "${EXPECT}")
  set(missing "")
  foreach(k IN LISTS EXPECT)
    if(NOT k IN_LIST kinds)
      list(APPEND missing ${k})
    endif()
  endforeach()
  foreach(v IN LISTS violations)
    message(STATUS "found (expected in the fixture): ${v}")
  endforeach()
  if(missing)
    message(FATAL_ERROR "the check missed violations of kind: ${missing}")
  endif()
  message(STATUS "every planted violation was found")
  return()
endif()
string(REPLACE ";" "\n  " graph "${edges}")
message(STATUS "folder graph (every edge points to a lower layer):\n  ${graph}")
if(violations)
  string(REPLACE ";" "\n  " text "${violations}")
  message(FATAL_ERROR "folder rules broken (docs/ARCHITECTURE.md):\n  ${text}")
endif()
list(LENGTH sources n)
message(STATUS "${n} source files follow the folder rules")
