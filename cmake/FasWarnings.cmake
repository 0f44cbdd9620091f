# fas_set_warnings(target): the project's warning set; FAS_WERROR makes them errors.
function(fas_set_warnings target)
  if(MSVC)
    target_compile_options(${target} PRIVATE /W4 $<$<BOOL:${FAS_WERROR}>:/WX>)
  else()
    target_compile_options(${target} PRIVATE -Wall -Wextra -Wshadow $<$<BOOL:${FAS_WERROR}>:-Werror>)
  endif()
endfunction()

if(FAS_SANITIZE)
  add_compile_options(-fsanitize=${FAS_SANITIZE} -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=${FAS_SANITIZE})
endif()
