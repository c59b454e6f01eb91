// The server's typed vocabulary as people read it: controllers ({kind, agent}) and end
// reasons (snake_case codes with a detail). The data keeps the server's spelling; only the
// labels here are for display.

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

const REASONS = {
  success: "success",
  step_limit: "step limit",
  diverged: "diverged",
  policy_error: "policy error",
  aborted: "aborted",
};

/** An end reason for people: `step limit`, `diverged (body w3 left the pipe)`. */
export function endReasonLabel(reason, detail) {
  if (!reason) return "—";
  const text = REASONS[reason] || reason;
  return detail ? `${text} (${detail})` : text;
}
