# Run with cmake -P: writes OUT, a C++ file holding every migrations/NNNN_*.sql
# as a string, so the binary carries its schema and the .sql files stay its
# single source. Inputs: OUT, DIR (the migrations folder), and optionally FUNC
# and HEADER: the function defined (default BundledMigrations, declared in
# server/store/migrations.h); the PostgreSQL schema in migrations/postgresql/
# is embedded as BundledPgMigrations (server/store/pg_migrations.h).
if(NOT FUNC)
  set(FUNC BundledMigrations)
endif()
if(NOT HEADER)
  set(HEADER server/store/migrations.h)
endif()
file(GLOB FILES "${DIR}/[0-9]*.sql")
set(body "// Generated from the migrations (${FUNC}) by cmake/EmbedMigrations.cmake. Do not edit.\n")
string(APPEND body "#include \"${HEADER}\"\n\nnamespace valet {\n\n")
string(APPEND body "std::span<const Migration> ${FUNC}() {\n  static const Migration kMigrations[] = {\n")
list(SORT FILES)
foreach(file IN LISTS FILES)
  get_filename_component(name "${file}" NAME_WE)
  string(REGEX MATCH "^([0-9]+)_" _ "${name}")
  if(NOT CMAKE_MATCH_1)
    message(FATAL_ERROR "${file}: migration file names must start with a number and '_', e.g. 0003_add_x.sql")
  endif()
  math(EXPR version "${CMAKE_MATCH_1}")
  file(READ "${file}" sql)
  string(APPEND body "      {${version}, \"${name}\", R\"valet_sql(${sql})valet_sql\"},\n")
endforeach()
string(APPEND body "  };\n  return kMigrations;\n}\n\n}  // namespace valet\n")
file(WRITE "${OUT}.tmp" "${body}")
file(COPY_FILE "${OUT}.tmp" "${OUT}" ONLY_IF_DIFFERENT)
