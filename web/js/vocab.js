// The server's typed vocabulary as people read it: controllers ({kind, agent}) as labels, and
// end reasons in the server's own snake_case codes (the same words as the trials and the CSV)
// with their detail.

/** Whether a human drives (alone or as the master of an agent's skills). */
export const isHuman = (controller) => controller.kind === "human" || controller.kind === "human_master";

/** `human`, the agent's name, or `human master over NAME`. */
export function controllerLabel(controller) {
  switch (controller.kind) {
    case "human":
      return "human";
    case "human_master":
      return `human master over ${controller.agent}`;
    default:
      return controller.agent;
  }
}

/** The key a controller is told apart by (kind and agent). */
export const controllerKey = (controller) => `${controller.kind}:${controller.agent || ""}`;

/**
 * An end reason as the server spells it everywhere (frames, trials, CSV): the snake_case code,
 * with its detail: `step_limit`, `aborted`, `diverged (body w3 left the pipe)`.
 */
export function endReasonLabel(reason, detail) {
  if (!reason) return "—";
  return detail ? `${reason} (${detail})` : reason;
}
