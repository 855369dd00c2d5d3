/* commands.h - subcommands of the `understory` program. Each returns the
 * process exit status (0 ok, 1 runtime failure, 2 usage error) and prints its
 * own usage on bad arguments. */
#ifndef US_COMMANDS_H
#define US_COMMANDS_H

int cmd_serve(int argc, char **argv);     /* cmd_serve.c */
int cmd_generate(int argc, char **argv);  /* cmd_generate.c */
int cmd_render(int argc, char **argv);    /* cmd_render.c */
int cmd_bench(int argc, char **argv);     /* cmd_bench.c */
int cmd_recipe(int argc, char **argv);    /* cmd_recipe.c: print default recipe / docs */

#endif
