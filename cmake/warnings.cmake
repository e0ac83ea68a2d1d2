# Warning sets. core/ is held to the strictest one, with -Werror.
set(OSFTDE_CORE_WARNINGS -Wall -Wextra -Wpedantic -Wshadow -Werror)
set(OSFTDE_WARNINGS -Wall -Wextra -Wpedantic -Wshadow -Werror)
